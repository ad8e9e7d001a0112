# Fault injection: the encoder of an upper winch (2, one of the closed form's fk_winches)
# sticks at sim time 2.5 s (mid-circle) and reads that value to the end, on the paper's circle
# (ideal cables). No drive can tell a frozen count from a drum at rest, so nothing flags it: the
# estimator's residual test finds it once the winch has moved on, leaves it out and reports
# DEGRADED; the controller tracks on the five-winch fit and the circle completes
# (docs/architecture.md, "Safety chain"). On elastic cables it does not (ibid., "Known gaps").
name: fault_encoder_stuck
description: "Paper's circle (ideal cables), encoder of winch 2 stuck from 2.5 s"
cable_model: ideal
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
encoder_fault: {winch: 2, kind: stuck, at_s: 2.5, duration_s: 0}
