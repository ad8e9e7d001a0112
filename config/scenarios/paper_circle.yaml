# The paper's experiment without disturbance (docs/model.md §7, Fig. 7-9): the circle
# of Eq. 24-26 with the exact quintic timing of Eq. 23, ideal cables (the paper's ADAMS
# set-up: each cable a force along its line).
name: paper_circle
description: "Paper's circle, r = 0.1 m about (-0.1, 0, -0.4) in 5 s, ideal cables"
cable_model: ideal
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
