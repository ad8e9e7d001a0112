# Fault injection: the estimator killed (SIGKILL) in the middle of the elastic circle; the
# deployment restarts it (deploy/sim.yaml: restart on-failure) while the controller rides
# through on its own kinematics. The circle must complete across the restart.
name: fault_estimator_kill
description: "Elastic circle with the estimator killed at 2 s and restarted by lcdr-launch"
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
  - {process: estimator, action: kill, at_s: 2.0}
