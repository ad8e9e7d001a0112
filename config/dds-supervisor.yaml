# A supervisor host's configuration: only the dds: section (lcdr-dds-supervisor --config reads
# nothing else; docs/multihost.md). The transport lists are overridden on the command line
# (--interfaces, --peers) by deploy/supervisor.yaml.
dds:
  domain_id: 0
  interfaces: [127.0.0.1]
  initial_peers: [127.0.0.1]
  shared_memory: true
  state_rate_hz: 50.0
  health_rate_hz: 10.0
  deadline_ms: 200.0
  stale_ms: 100.0
  heartbeat_timeout_ms: 500.0
  ack_timeout_ms: 2000.0
  max_commands_per_s: 20.0
  command_burst: 10
