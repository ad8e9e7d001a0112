# Fault injection: the encoder of a lower winch (5) sticks at sim time 2.5 s
# (mid-circle) and reads that value to the end, on the elastic circle. No drive can tell a
# frozen count from a winch at rest, so nothing flags it: the estimator's residual test finds it
# once the winch has moved on, excludes that winch and reports DEGRADED; the controller tracks
# on the five-winch fit and the circle completes (docs/architecture.md, "Safety chain").
name: fault_encoder_stuck_lower
description: "Elastic circle, encoder of winch 5 stuck from 2.5 s"
cable_model: elastic
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
encoder_fault: {winch: 5, kind: stuck, at_s: 2.5, duration_s: 0}
