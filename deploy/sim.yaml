# The simulation deployment: the ODE simulator in place of the robot, and the control
# chain (estimator, controller, planner) on one host. Schema: deploy/README.md.
#
#   build/bin/lcdr-launch deploy/sim.yaml                           # lockstep, ideal cables
#   build/bin/lcdr-launch deploy/sim.yaml --set SIM_MODE=realtime --set LOOP_POLICY=fifo --set CABLE_MODEL=elastic
#   build/bin/lcdr-launch deploy/sim.yaml --set DURATION=20         # ends when the sim does
#   LCM_DEFAULT_URL="udpm://239.255.76.67:7701?ttl=0" build/bin/lcdr-launch deploy/sim.yaml
#   build/bin/lcdr-launch deploy/sim.yaml --set DDS_DOMAIN=5             # the DDS bridge on domain 5
#   build/bin/lcdr-launch deploy/sim.yaml --set VIEWER_PORT=8076         # the 3D view on http://127.0.0.1:8076/
description: LCDR in simulation (lcdr-sim + estimator + controller + planner + DDS bridge + viewer)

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
  LOOP_POLICY: other        # the loop's scheduling: fifo for SIM_MODE=realtime; other in lockstep,
                            # where the loop runs flat out and SCHED_FIFO makes it a CPU hog
                            # (the kernel's RT throttling then stalled it for > 1 s: deploy/README.md)
  VIEWER_PORT: "0"          # lcdr-viewer's port on 127.0.0.1; 0 = a free one (printed: "serving http://...")

# Real-time settings (deploy/README.md, "Real-time settings", with the measurements behind
# them): the loop (sim -> estimator -> controller -> sim) on CPU 1 with its memory locked,
# under SCHED_FIFO with --set LOOP_POLICY=fifo (for real time), the simulator highest (it keeps
# the period), the estimator above the controller (so that the estimate of sample k is there
# when the controller answers sample k); the planner and the bridge on CPU 0 at normal
# priority (policy: other, also when lcdr-launch itself runs under chrt). Without
# CAP_SYS_NICE they all run under SCHED_OTHER and say so (lcdr-launch --status).
processes:
  - name: sim
    command: [lcdr-sim, --mode, "${SIM_MODE}", --cable-model, "${CABLE_MODEL}",
              --duration, "${DURATION}", "--start-pos=${START_POS}", --config, "${LCDR_CONFIG}",
              "--sim-config=${SIM_CONFIG}"]
    required: true
    realtime: {policy: "${LOOP_POLICY}", priority: 20, cpus: [1], lock_memory: true}
    restart: never
  - name: estimator
    # The estimator compensates cable stretch for elastic cables only (ideal-cable
    # encoders read the geometric length).
    command: [lcdr-estimator, --config, "${LCDR_CONFIG}", --cable-model, "${CABLE_MODEL}"]
    required: true
    realtime: {policy: "${LOOP_POLICY}", priority: 18, cpus: [1], lock_memory: true}
    restart: on-failure      # the controller rides through on its own kinematics meanwhile
    restart_limit: 3
  - name: controller
    command: [lcdr-controller, --config, "${LCDR_CONFIG}", --cable-model, "${CABLE_MODEL}"]
    realtime: {policy: "${LOOP_POLICY}", priority: 16, cpus: [1], lock_memory: true}
    # Not required: the robot side outlives the controller. If it dies, the actuator layer stops
    # the platform taut by itself and the simulator runs on; a controller started again by hand
    # resumes from where the platform is (deploy/README.md).
    required: false
    restart: never           # a controller restart is the operator's decision
  - name: planner
    command: [lcdr-planner, --config, "${LCDR_CONFIG}"]
    required: true
    realtime: {policy: other, cpus: [0]}
    restart: on-failure
    restart_limit: 3
  - name: dds-bridge
    # The door to external supervisors (DDS, loopback only by default). Not required: the
    # control chain runs on without it.
    command: [lcdr-dds-bridge, --config, "${LCDR_CONFIG}", --domain, "${DDS_DOMAIN}"]
    required: false
    realtime: {policy: other, cpus: [0]}
    restart: on-failure
  - name: viewer
    # The live 3D view in a browser (read-only, loopback only). Not required: the chain runs on
    # without it. Port 0 by default so that deployments side by side (tests, lcdr-run) never
    # collide; the launcher's output names the address.
    command: [lcdr-viewer, --config, "${LCDR_CONFIG}", --port, "${VIEWER_PORT}"]
    required: false
    # A bystander at normal priority, off the loop's CPU, whatever the launcher runs under: it
    # reads every loop message, and inheriting a launcher's chrt -f 10 it took 40 % of CPU 0 at
    # FIFO and starved the planner (missions unanswered for 17 s).
    realtime: {policy: other, cpus: [0]}
    restart: on-failure
