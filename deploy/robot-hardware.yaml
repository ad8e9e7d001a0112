# The robot host of a multi-host deployment, on the hardware: lcdr-drive-gateway on the
# CANopen bus of the six winch drives. The control chain runs on the control host
# (control.yaml); hosts and LCM URL from the deployment file. docs/multihost.md.
#
#   build/bin/lcdr-launch deploy/robot-hardware.yaml
#   build/bin/lcdr-launch deploy/robot-hardware.yaml --set BUS=socketcan:can1
description: LCDR robot host, hardware (lcdr-drive-gateway on SocketCAN)

deployment: "${DEPLOYMENT}"
host: robot

defaults:
  DEPLOYMENT: deployment.yaml
  BUS: "socketcan:can0"
  # Defined so that lcdr-run's --set flags are accepted; not used here (the robot's cables are
  # elastic by nature: the control host's estimator must run with CABLE_MODEL=elastic).
  SIM_MODE: realtime
  CABLE_MODEL: elastic
  DURATION: "0"
  START_POS: "0,0,-0.4"
  DDS_DOMAIN: "0"

processes:
  - name: drive_gateway
    command: [lcdr-drive-gateway, --bus, "${BUS}", --config, "${LCDR_CONFIG}"]
    required: true
    restart: never
