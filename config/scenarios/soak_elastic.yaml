# A minute of real-time running: the paper's circle (elastic cables) slowed to 60 s, for the
# timing figures of a long run (commands later than their step, actuator-side latency), measured
# by scripts/demo with CPU-bound processes beside the loop.
name: soak_elastic
description: "Elastic circle slowed to 60 s: a minute of real-time running"
cable_model: elastic
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 60.0
