# The paper's disturbance (Fig. 10): a step force after a quarter of the path
# (beta = pi/2, t = 1.80 s into the circle). The printed 5000 N on 2 kg cannot be
# reproduced literally (docs/model.md §7: the platform would swing ~0.75 m, out of the
# frame); the claim that can be, the ~0.3 s settling, does not depend on the amplitude
# while no tension bound is active. So: 20 N along +x, ideal cables.
name: paper_disturbance
description: "Paper's circle, 20 N step along +x at beta = pi/2, ideal cables"
cable_model: ideal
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
  duration_s: 0.0          # a step: it stays on
