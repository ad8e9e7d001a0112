# Fault injection: the encoder of an upper winch (3) jumps by 20 mm at sim time 2.5 s
# (mid-circle) and stays off to the end, on the paper's circle (ideal cables). The simulated
# drive sees a count step its drum cannot make and flags it (FAULT_ENCODER): the estimator leaves
# that winch out without a search and reports DEGRADED; the controller tracks on the five-winch
# fit and the circle completes (docs/architecture.md, "Safety chain"). On elastic cables it does
# not (ibid., "Known gaps").
name: fault_encoder_jump
description: "Paper's circle (ideal cables), encoder of winch 3 jumps by 20 mm at 2.5 s"
cable_model: ideal
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
encoder_fault: {winch: 3, kind: jump, at_s: 2.5, duration_s: 0, offset_m: 0.02}
