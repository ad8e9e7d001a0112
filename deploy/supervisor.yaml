# The supervisor host of a multi-host deployment: DDS only (it is not on the LCM bus). It
# watches the robot through the control host's DDS bridge; commands are sent by hand with
# lcdr-dds-supervisor (docs/multihost.md):
#
#   build/bin/lcdr-launch deploy/supervisor.yaml --config config/dds-supervisor.yaml
#   build/bin/lcdr-dds-supervisor --config config/dds-supervisor.yaml --interfaces 127.0.0.1,192.168.10.3 \
#       --peers 192.168.10.2 move-to --target 0,0,-0.45
#
# --config names a file with a dds: section (config/dds-supervisor.yaml has only that; a whole
# lcdr.yaml works too).
description: LCDR supervisor host (DDS watch of the control host's bridge)

deployment: "${DEPLOYMENT}"
host: supervisor

defaults:
  DEPLOYMENT: deployment.yaml
  DDS_DOMAIN: "0"
  WATCH_EVERY_S: "10"             # a summary line this often [s]

processes:
  - name: dds-watch
    command: [lcdr-dds-supervisor, --config, "${LCDR_CONFIG}", --domain, "${DDS_DOMAIN}",
              --interfaces, "127.0.0.1,${HOST_ADDRESS}", --peers, "${ADDRESS_CONTROL}",
              watch, --duration, "0", --every, "${WATCH_EVERY_S}"]
    heartbeat: false         # a DDS program: no HEARTBEAT
    required: true
    restart: on-failure
    restart_limit: 100
