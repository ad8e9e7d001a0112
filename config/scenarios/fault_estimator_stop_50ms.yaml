# Fault injection: the estimator frozen (SIGSTOP) for 50 ms in the middle of the elastic circle,
# a stall a busy host can produce. The controller rides through on its own estimate of each
# sample (docs/architecture.md, "Safety chain"); the circle must complete within the path
# bound, and the ride-through is reported in the faults list.
name: fault_estimator_stop_50ms
description: "Elastic circle with the estimator stopped (SIGSTOP) for 50 ms at 2 s"
cable_model: elastic
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
process_faults:
  - {process: estimator, action: stop, at_s: 2.0, duration_s: 0.05}
