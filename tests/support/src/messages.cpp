#include "lcdr/testing/messages.h"

namespace lcdr::testing {

cable_state_t cableStateAt(const model::RobotModel& model, std::int64_t utime, const Eigen::Vector3d& p_OM,
                           const Eigen::Vector3d& v_OM, std::int8_t actuator_mode, double tension_n) {
  const int n = model.numWinches();
  Eigen::VectorXd lengths;
  model.winchLengths(p_OM, lengths);
  Eigen::MatrixX3d J;
  model.winchLengthJacobian(p_OM, J);
  const Eigen::VectorXd speeds = J * v_OM;
  cable_state_t s{};
  s.utime = utime;
  s.source = cable_state_t::SOURCE_SIMULATOR;
  s.actuator_mode = actuator_mode;
  s.num_winches = static_cast<std::int16_t>(n);
  s.length_m.assign(lengths.data(), lengths.data() + n);
  s.speed_mps.assign(speeds.data(), speeds.data() + n);
  s.tension_n.assign(static_cast<std::size_t>(n), tension_n);
  s.setpoint_tension_n.assign(static_cast<std::size_t>(n), tension_n);
  s.fault.assign(static_cast<std::size_t>(n), 0);
  s.drive_state.assign(static_cast<std::size_t>(n), cable_state_t::DRIVE_NONE);
  return s;
}

pose_estimate_t poseEstimateAt(std::int64_t sensor_utime, const Eigen::Vector3d& p_OM, std::int8_t health,
                               const Eigen::Vector3d& v_OM) {
  pose_estimate_t e{};
  e.utime = e.sensor_utime = sensor_utime;
  for (int i = 0; i < 3; ++i) {
    e.position_m[i] = p_OM[i];
    e.velocity_mps[i] = v_OM[i];
  }
  e.health = health;
  e.excluded_winch = -1;
  e.num_winches = 6;
  e.residual_m.assign(6, 0.0);
  return e;
}

heartbeat_t heartbeatOf(const std::string& name, std::int32_t pid, std::int8_t state, const std::string& host) {
  heartbeat_t h{};
  h.name = name;
  h.pid = pid;
  h.state = state;
  h.host = host;
  h.instance_id = "boot-" + host + ":" + std::to_string(pid) + ":1700000000";
  h.num_counters = 0;
  return h;
}

}  // namespace lcdr::testing
