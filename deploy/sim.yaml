# The simulation deployment: the ODE simulator in place of the robot, and the control
# chain (estimator, controller, planner) on one host. Schema: deploy/README.md.
#
#   build/bin/lcdr-launch deploy/sim.yaml                           # lockstep, ideal cables
#   build/bin/lcdr-launch deploy/sim.yaml --set SIM_MODE=realtime --set CABLE_MODEL=elastic
#   build/bin/lcdr-launch deploy/sim.yaml --set DURATION=20         # ends when the sim does
#   LCM_DEFAULT_URL="udpm://239.255.76.67:7701?ttl=0" build/bin/lcdr-launch deploy/sim.yaml
#   build/bin/lcdr-launch deploy/sim.yaml --set DDS_DOMAIN=5             # the DDS bridge on domain 5
description: LCDR in simulation (lcdr-sim + estimator + controller + planner + DDS bridge)

# Loopback multicast, ttl=0: nothing leaves the host. $LCM_DEFAULT_URL or --lcm-url
# override it, so that two deployments can run side by side.
lcm_url: "udpm://239.255.76.67:7667?ttl=0"

# Overridden by the environment and by --set NAME=VALUE.
defaults:
  SIM_MODE: lockstep        # realtime | lockstep
  CABLE_MODEL: ideal        # ideal | elastic
  DURATION: "0"             # sim time [s]; 0 = until stopped; otherwise the sim's exit ends the run
  SIM_CONFIG: ""            # the simulated robot's own config (a robot that differs from the model); "": ${LCDR_CONFIG}
  START_POS: "0,0,-0.4"     # initial platform position X,Y,Z [m] in {O}
  DDS_DOMAIN: "0"           # DDS domain of the bridge (loopback only, config dds:)

processes:
  - name: sim
    command: [lcdr-sim, --mode, "${SIM_MODE}", --cable-model, "${CABLE_MODEL}",
              --duration, "${DURATION}", "--start-pos=${START_POS}", --config, "${LCDR_CONFIG}",
              "--sim-config=${SIM_CONFIG}"]
    required: true
    restart: never
  - name: estimator
    # The estimator compensates cable stretch for elastic cables only (ideal-cable
    # encoders read the geometric length).
    command: [lcdr-estimator, --config, "${LCDR_CONFIG}", --cable-model, "${CABLE_MODEL}"]
    required: true
    restart: on-failure      # harmless: the controller holds on a stale estimate meanwhile
    restart_limit: 3
  - name: controller
    command: [lcdr-controller, --config, "${LCDR_CONFIG}"]
    required: true
    restart: never           # a controller restart is the operator's decision (the sim brakes meanwhile)
  - name: planner
    command: [lcdr-planner, --config, "${LCDR_CONFIG}"]
    required: true
    restart: on-failure
    restart_limit: 3
  - name: dds-bridge
    # The door to external supervisors (DDS, loopback only by default). Not required: the
    # control chain runs on without it.
    command: [lcdr-dds-bridge, --config, "${LCDR_CONFIG}", --domain, "${DDS_DOMAIN}"]
    required: false
    restart: on-failure
