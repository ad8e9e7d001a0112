# The calibration mission (README.md, "Calibration"): an excitation path through the
# tension-feasible workspace for lcdr-calibrate. Rest-to-rest moves (the platform stops at
# every waypoint, where the static balance holds) at a slow speed, spread over the three
# axes and two heights, so that every lower anchor, every encoder zero and EA are seen from
# many directions and tensions.
name: calibration
description: "Calibration excitation: rest-to-rest moves through the workspace (elastic cables)"
cable_model: elastic
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 0.5
mission:
  kind: waypoints
  waypoints_m:
    - [0.12, 0.0, -0.4]
    - [0.12, 0.12, -0.32]
    - [-0.12, 0.12, -0.5]
    - [-0.12, -0.12, -0.32]
    - [0.12, -0.12, -0.5]
    - [0.0, 0.0, -0.28]
    - [0.0, 0.0, -0.58]
    - [-0.15, 0.0, -0.45]
    - [0.15, 0.0, -0.35]
    - [0.0, 0.15, -0.45]
    - [0.0, -0.15, -0.38]
    - [0.0, 0.0, -0.4]
  max_speed_mps: 0.1
