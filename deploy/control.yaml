# The control host of a multi-host deployment: estimator, controller, planner and the DDS
# bridge; the simulator or the drive gateway runs on the robot host (robot-sim.yaml,
# robot-hardware.yaml). Hosts, LCM URL and cable model from the deployment file. docs/multihost.md.
#
#   build/bin/lcdr-launch deploy/control.yaml
#   build/bin/lcdr-launch deploy/control.yaml --record run.lcmlog        # recorded on this host
description: LCDR control host (estimator + controller + planner + DDS bridge)

deployment: "${DEPLOYMENT}"
host: control

defaults:
  DEPLOYMENT: deployment.yaml
  CABLE_MODEL: elastic      # ideal | elastic; the deployment file's cable_model overrides this default
  DDS_DOMAIN: "0"
  # Defined for lcdr-run's sake; the simulator on the robot host uses them.
  SIM_MODE: realtime
  DURATION: "0"
  START_POS: "0,0,-0.4"

processes:
  - name: estimator
    command: [lcdr-estimator, --config, "${LCDR_CONFIG}", --cable-model, "${CABLE_MODEL}"]
    required: true
    restart: on-failure      # the controller latches HOLD meanwhile; `lcdr-mission mode track` resumes
    restart_limit: 3
  - name: controller
    command: [lcdr-controller, --config, "${LCDR_CONFIG}", --cable-model, "${CABLE_MODEL}"]
    required: true
    restart: never
  - name: planner
    command: [lcdr-planner, --config, "${LCDR_CONFIG}"]
    required: true
    restart: on-failure
    restart_limit: 3
  - name: dds-bridge
    # Loopback (supervisors on this host) and the LAN address (the supervisor host); discovery
    # peers: this host and the supervisor host.
    command: [lcdr-dds-bridge, --config, "${LCDR_CONFIG}", --domain, "${DDS_DOMAIN}",
              --interfaces, "127.0.0.1,${HOST_ADDRESS}", --peers, "127.0.0.1,${ADDRESS_SUPERVISOR}"]
    required: false
    restart: on-failure
