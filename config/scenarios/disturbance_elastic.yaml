# The same step disturbance on the physical robot model: elastic cables, drums,
# quantised encoders, and the real tension limits of config/lcdr.yaml.
name: disturbance_elastic
description: "Paper's circle, 20 N step along +x at beta = pi/2, elastic cables"
cable_model: elastic
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
disturbance:
  at_beta_rad: 1.5707963267948966
  force_n: [20.0, 0.0, 0.0]
  duration_s: 0.0
