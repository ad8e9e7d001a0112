# The robot: the drive gateway on the SocketCAN interface of the six CiA 402 winch drives,
# and the control chain; no simulator. Schema and variables: deploy/README.md.
#
#   build/bin/lcdr-launch deploy/hardware.yaml                     # can0
#   build/bin/lcdr-launch deploy/hardware.yaml --set BUS=socketcan:can1
description: LCDR on the hardware (lcdr-drive-gateway on SocketCAN + estimator + controller + planner)

lcm_url: "udpm://239.255.76.67:7667?ttl=0"

defaults:
  BUS: "socketcan:can0"
  # Defined so that lcdr-run's --set flags are accepted; not used by any process here (the
  # robot has no sim time, no start position and elastic cables by nature).
  SIM_MODE: realtime
  CABLE_MODEL: elastic
  DURATION: "0"
  START_POS: "0,0,-0.4"
  DDS_DOMAIN: "0"           # DDS domain of the bridge (loopback only by default, config dds:)

# Real-time settings (deploy/README.md, "Real-time settings"): the loop (gateway -> estimator
# -> controller -> gateway) under SCHED_FIFO (the estimator above the controller, so that
# estimate k is there when the controller answers k), with
# memory locked, the gateway highest (its SYNC is the clock); the planner and the bridge at
# normal priority. Without CAP_SYS_NICE all run under SCHED_OTHER and say so.
processes:
  - name: drive_gateway
    command: [lcdr-drive-gateway, --bus, "${BUS}", --config, "${LCDR_CONFIG}"]
    required: true
    realtime: {policy: fifo, priority: 20, cpus: [1], lock_memory: true}
    restart: never
  - name: estimator
    command: [lcdr-estimator, --config, "${LCDR_CONFIG}", --cable-model, elastic]
    required: true
    realtime: {policy: fifo, priority: 18, cpus: [1], lock_memory: true}
    restart: never
  - name: controller
    command: [lcdr-controller, --config, "${LCDR_CONFIG}", --cable-model, elastic]
    required: true
    realtime: {policy: fifo, priority: 16, cpus: [1], lock_memory: true}
    restart: never
  - name: planner
    command: [lcdr-planner, --config, "${LCDR_CONFIG}"]
    required: true
    realtime: {policy: other, cpus: [0]}
    restart: never
  - name: dds-bridge
    # The door to external supervisors (DDS). Not required: the control chain runs on without it.
    command: [lcdr-dds-bridge, --config, "${LCDR_CONFIG}", --domain, "${DDS_DOMAIN}"]
    required: false
    realtime: {policy: other, cpus: [0]}
    restart: on-failure
