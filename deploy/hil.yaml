# Hardware in the loop: the real drive gateway (CANopen master) against the simulator acting
# as the six CiA 402 winch drives on a unix-domain test bus, and the control chain unchanged:
#   planner -> controller -> gateway -> CAN frames -> emulated drives -> physics -> encoders
#   -> gateway -> estimator -> controller.   Schema and variables: deploy/README.md.
#
#   build/bin/lcdr-launch deploy/hil.yaml
#   build/bin/lcdr-launch deploy/hil.yaml --set BUS=unix:/tmp/other.sock      # a second one beside it
#   build/bin/lcdr-run config/scenarios/paper_circle_elastic.yaml --deploy deploy/hil.yaml
#   build/bin/lcdr-launch deploy/hil.yaml --set DRIVE_FAULT=2:1.5             # winch 2's drive faults at 1.5 s
description: LCDR hardware-in-the-loop (lcdr-sim as CANopen drives + lcdr-drive-gateway + estimator + controller + planner)

lcm_url: "udpm://239.255.76.67:7667?ttl=0"

defaults:
  # lcdr-run passes SIM_MODE, CABLE_MODEL, START_POS and DURATION to every manifest.
  SIM_MODE: lockstep        # not used here: the gateway's SYNC is the clock (deploy/README.md)
  CABLE_MODEL: elastic      # not used here: drives turn drums, so the HIL chain is always elastic
  DURATION: "0"             # sim time [s]; 0 = until stopped; otherwise the sim's exit ends the run
  SIM_CONFIG: ""            # the simulated robot's own config (a robot that differs from the model); "": ${LCDR_CONFIG}
  START_POS: "0,0,-0.4"     # initial platform position X,Y,Z [m] in {O}
  DDS_DOMAIN: "0"           # DDS domain of the bridge (loopback only by default, config dds:)
  BUS: "unix:/tmp/lcdr-hil-bus.sock"   # the test bus (the simulator binds it, the gateway connects)
  DRIVE_FAULT: none         # WINCH:T[:CODE]: that winch's drive faults at sim time T (tests)

# Real-time settings (deploy/README.md, "Real-time settings"): the loop (gateway -> estimator
# -> controller -> gateway, and the emulated drives answering each SYNC) under SCHED_FIFO (the
# estimator above the controller, so that estimate k is there when the controller answers k), with
# memory locked on CPU 1, the gateway highest (its SYNC is the clock); the emulated drives
# (sim) under SCHED_FIFO on CPU 0: they are the hardware, and their physics between two SYNCs
# starved the estimator on a shared CPU (measured); the planner and the bridge at normal
# priority. Without CAP_SYS_NICE all run under SCHED_OTHER and say so.
processes:
  - name: sim
    command: [lcdr-sim, --drives, canopen, --bus, "${BUS}", --cable-model, elastic,
              --duration, "${DURATION}", "--start-pos=${START_POS}",
              --inject-drive-fault, "${DRIVE_FAULT}", --config, "${LCDR_CONFIG}",
              "--sim-config=${SIM_CONFIG}"]
    required: true
    realtime: {policy: fifo, priority: 19, cpus: [0], lock_memory: true}
    restart: never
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
