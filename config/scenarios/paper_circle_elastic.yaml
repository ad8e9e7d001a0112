# The paper's circle on the physical robot model: elastic cables on torque-driven drums,
# quantised encoders (sim.quantize_encoders), the estimator compensating stretch.
name: paper_circle_elastic
description: "Paper's circle with elastic cables, drums and encoder quantisation"
cable_model: elastic
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
