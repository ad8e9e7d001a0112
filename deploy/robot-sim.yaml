# The robot host of a multi-host deployment, simulated: lcdr-sim in place of the robot. The
# control chain runs on the control host (control.yaml); the hosts, the LCM URL and the cable
# model come from the deployment file (deployment.yaml). docs/multihost.md.
#
#   build/bin/lcdr-launch deploy/robot-sim.yaml                                  # on the robot host
#   build/bin/lcdr-launch deploy/robot-sim.yaml --set DEPLOYMENT=/etc/lcdr/deployment.yaml
#   build/bin/lcdr-launch deploy/robot-sim.yaml --set SIM_MODE=lockstep         # lockstep over the LAN
description: LCDR robot host, simulated (lcdr-sim)

deployment: "${DEPLOYMENT}"   # relative to this file unless absolute
host: robot

defaults:
  DEPLOYMENT: deployment.yaml
  SIM_MODE: realtime        # realtime | lockstep (lockstep waits for each CABLE_CMD across the LAN)
  CABLE_MODEL: elastic      # ideal | elastic; the deployment file's cable_model overrides this default
  DURATION: "0"             # sim time [s]; 0 = until stopped
  START_POS: "0,0,-0.4"     # initial platform position X,Y,Z [m] in {O}
  DDS_DOMAIN: "0"           # defined for lcdr-run's sake; not used on this host

processes:
  - name: sim
    command: [lcdr-sim, --mode, "${SIM_MODE}", --cable-model, "${CABLE_MODEL}",
              --duration, "${DURATION}", "--start-pos=${START_POS}", --config, "${LCDR_CONFIG}"]
    required: true
    restart: never
