# Fault injection: the controller killed (SIGKILL) in the middle of the elastic circle. The
# robot side outlives it: the actuator layer holds, then stops the platform taut by itself
# (libs/actuator). The mission is not completed (lcdr-run exits 1); the test checks the stop.
name: fault_controller_kill
description: "Elastic circle with the controller killed at 2 s: the actuator layer stops the platform"
cable_model: elastic
start_pos_m: [0.0, 0.0, -0.4]
settle_s: 0.3
after_s: 1.5
mission:
  kind: circle
  center_m: [-0.1, 0.0, -0.4]
  radius_m: 0.1
  duration_s: 5.0
process_faults:
  - {process: controller, action: kill, at_s: 2.0}
