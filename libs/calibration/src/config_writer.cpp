// The config as YAML, every key of config/lcdr.yaml's schema (libs/config), numbers at full
// precision so that parseConfig reads back the same doubles.
#include <filesystem>
#include <sstream>

#include "lcdr/calibration/calibration.h"
#include "lcdr/config/yaml_text.h"

namespace lcdr::calibration {
namespace {

std::string num(double v) { return config::yamlNumber(v); }

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

template <class List>
std::string list(const List& values) {
  std::string out = "[";
  bool first = true;
  for (const auto& v : values) {
    out += (first ? "" : ", ") + num(static_cast<double>(v));
    first = false;
  }
  return out + "]";
}

std::string quoted(const std::string& s) { return config::yamlQuoted(s); }

const char* boolean(bool b) { return b ? "true" : "false"; }

}  // namespace

std::string toYaml(const config::LcdrConfig& c, const std::string& header_comment) {
  std::ostringstream y;
  if (!header_comment.empty()) {
    std::istringstream in(header_comment);
    std::string line;
    while (std::getline(in, line)) y << "# " << line << "\n";
    y << "\n";
  }
  const auto& r = c.robot;
  y << "robot:\n"
    << "  name: " << quoted(r.name) << "\n"
    << "  mass_kg: " << num(r.mass_kg) << "\n"
    << "  inertia_kgm2: " << vec(r.inertia_kgm2) << "\n"
    << "  com_offset_m: " << vec(r.p_MG) << "\n"
    << "  com_uncertainty_m: " << num(r.com_uncertainty_m) << "\n"
    << "  gravity_mps2: " << vec(r.gravity_mps2) << "\n"
    << "  cables:\n";
  for (const auto& k : r.cables) {
    y << "    - {name: " << quoted(k.name) << ", winch: " << k.winch + 1 << ", anchor_m: " << vec(k.p_OA)
      << ", attachment_m: " << vec(k.p_MB);
    if (k.has_length_offset) y << ", length_offset_m: " << num(k.length_offset_m);
    y << "}\n";
  }
  y << "  winches:\n";
  for (const auto& w : r.winches) {
    y << "    - {name: " << quoted(w.name) << ", drum_radius_m: " << num(w.drum_radius_m)
      << ", drum_inertia_kgm2: " << num(w.drum_inertia_kgm2) << ", drum_damping_nms: " << num(w.drum_damping_nms)
      << ", encoder_counts_per_rev: " << w.encoder_counts_per_rev << ", length_offset_m: " << num(w.length_offset_m)
      << "}\n";
  }
  if (r.has_level_position) y << "  level_position_m: " << vec(r.p_level) << "\n";
  y << "  fk_winches: [" << r.fk_winches[0] + 1 << ", " << r.fk_winches[1] + 1 << ", " << r.fk_winches[2] + 1 << "]\n"
    << "  cable_axial_stiffness_n: " << num(r.cable_axial_stiffness_n) << "\n"
    << "  cable_damping_ratio: " << num(r.cable_damping_ratio) << "\n\n";

  const auto& l = c.limits;
  y << "limits:\n"
    << "  t_min_n: " << num(l.t_min_n) << "\n"
    << "  t_max_n: " << num(l.t_max_n) << "\n"
    << "  workspace_min_m: " << vec(l.workspace_min_m) << "\n"
    << "  workspace_max_m: " << vec(l.workspace_max_m) << "\n"
    << "  max_speed_mps: " << num(l.max_speed_mps) << "\n"
    << "  max_accel_mps2: " << num(l.max_accel_mps2) << "\n"
    << "  tension_margin_n: " << num(l.tension_margin_n) << "\n\n";

  const auto& k = c.control;
  y << "control:\n"
    << "  kp: " << vec(k.kp) << "\n"
    << "  kd: " << vec(k.kd) << "\n"
    << "  ki: " << vec(k.ki) << "\n"
    << "  integrator_limit_ms: " << num(k.integrator_limit_ms) << "\n"
    << "  estimate_wait_ms: " << num(k.estimate_wait_ms) << "\n"
    << "  fallback_max_s: " << num(k.fallback_max_s) << "\n"
    << "  extrapolate_max_ms: " << num(k.extrapolate_max_ms) << "\n"
    << "  max_setpoint_jump_m: " << num(k.max_setpoint_jump_m) << "\n"
    << "  actuation_delay_ms: " << num(k.actuation_delay_ms) << "\n"
    << "  feedback_lowpass_hz: " << num(k.feedback_lowpass_hz) << "\n\n";

  const auto& ra = c.rates;
  y << "rates:\n"
    << "  control_rate_hz: " << num(ra.control_rate_hz) << "\n"
    << "  physics_rate_hz: " << num(ra.physics_rate_hz) << "\n"
    << "  heartbeat_rate_hz: " << num(ra.heartbeat_rate_hz) << "\n\n";

  const auto& a = c.actuator;
  y << "actuator:\n"
    << "  watchdog_ms: " << num(a.watchdog_ms) << "\n"
    << "  hold_grace_ms: " << num(a.hold_grace_ms) << "\n"
    << "  stop_bandwidth_radps: " << num(a.stop_bandwidth_radps) << "\n"
    << "  stop_jerk_mps3: " << num(a.stop_jerk_mps3) << "\n\n";

  const auto& s = c.sim;
  y << "sim:\n"
    << "  cable_model: " << config::toString(s.cable_model) << "\n"
    << "  quantize_encoders: " << boolean(s.quantize_encoders) << "\n"
    << "  encoder_noise_counts: " << num(s.encoder_noise_counts) << "\n"
    << "  speed_noise_mps: " << num(s.speed_noise_mps) << "\n"
    << "  tension_noise_n: " << num(s.tension_noise_n) << "\n"
    << "  seed: " << s.seed << "\n"
    << "  lockstep_timeout_ms: " << num(s.lockstep_timeout_ms) << "\n"
    << "  extra_delay_ms: " << num(s.extra_delay_ms) << "\n";
  if (!s.encoder_zero_offset_m.empty()) y << "  encoder_zero_offset_m: " << list(s.encoder_zero_offset_m) << "\n";
  if (s.encoder_fault) y << "  encoder_fault: " << config::encoderFaultYaml(*s.encoder_fault) << "\n";
  y << "\n";

  const auto& e = c.estimator;
  y << "estimator:\n"
    << "  encoder_sigma_counts: " << num(e.encoder_sigma_counts) << "\n"
    << "  robust_loss_scale: " << num(e.robust_loss_scale) << "\n"
    << "  max_iterations: " << e.max_iterations << "\n"
    << "  fault_threshold_sigma: " << num(e.fault_threshold_sigma) << "\n"
    << "  tension_sigma_n: " << num(e.tension_sigma_n) << "\n"
    << "  disturbance_walk_mps2_per_sqrt_s: " << num(e.disturbance_walk_mps2_per_sqrt_s) << "\n"
    << "  tension_blend_tau_s: " << num(e.tension_blend_tau_s) << "\n"
    << "  compensate_stretch: " << boolean(e.compensate_stretch) << "\n"
    << "  compensate_tilt: " << boolean(e.compensate_tilt) << "\n"
    << "  model_sigma_m: " << num(e.model_sigma_m) << "\n"
    << "  elastic_model_sigma_m: " << num(e.elastic_model_sigma_m) << "\n"
    << "  identify_compliance: " << boolean(e.identify_compliance) << "\n"
    << "  compliance_scale_min: " << num(e.compliance_scale_min) << "\n"
    << "  compliance_scale_max: " << num(e.compliance_scale_max) << "\n"
    << "  compliance_prior_sigma: " << num(e.compliance_prior_sigma) << "\n"
    << "  compliance_walk_per_sqrt_s: " << num(e.compliance_walk_per_sqrt_s) << "\n"
    << "  compliance_noise_m: " << num(e.compliance_noise_m) << "\n"
    << "  identify_com_offset: " << boolean(e.identify_com_offset) << "\n\n";

  const auto& p = c.planner;
  y << "planner:\n"
    << "  check_step_s: " << num(p.check_step_s) << "\n"
    << "  segment_s: " << num(p.segment_s) << "\n"
    << "  max_duration_s: " << num(p.max_duration_s) << "\n"
    << "  max_waypoints: " << p.max_waypoints << "\n";

  if (c.drives.present) {
    const auto& d = c.drives;
    y << "\ndrives:\n"
      << "  node_ids: " << list(d.node_ids) << "\n"
      << "  gear_ratio: " << num(d.gear_ratio) << "\n"
      << "  rated_torque_nm: " << num(d.rated_torque_nm) << "\n"
      << "  zero_offset_counts: " << list(d.zero_offset_counts) << "\n"
      << "  sdo_timeout_ms: " << num(d.sdo_timeout_ms) << "\n"
      << "  boot_timeout_ms: " << num(d.boot_timeout_ms) << "\n"
      << "  heartbeat_producer_ms: " << num(d.heartbeat_producer_ms) << "\n"
      << "  heartbeat_timeout_ms: " << num(d.heartbeat_timeout_ms) << "\n"
      << "  tpdo_timeout_cycles: " << d.tpdo_timeout_cycles << "\n"
      << "  sync_timeout_ms: " << num(d.sync_timeout_ms) << "\n"
      << "  rpdo_transmission_type: " << d.rpdo_transmission_type << "\n";
  }

  const auto& dd = c.dds;
  y << "\ndds:\n"
    << "  domain_id: " << dd.domain_id << "\n"
    << "  interfaces: [";
  for (std::size_t i = 0; i < dd.interfaces.size(); ++i) y << (i ? ", " : "") << quoted(dd.interfaces[i]);
  y << "]\n"
    << "  initial_peers: [";
  for (std::size_t i = 0; i < dd.initial_peers.size(); ++i) y << (i ? ", " : "") << quoted(dd.initial_peers[i]);
  y << "]\n"
    << "  shared_memory: " << boolean(dd.shared_memory) << "\n"
    << "  state_rate_hz: " << num(dd.state_rate_hz) << "\n"
    << "  health_rate_hz: " << num(dd.health_rate_hz) << "\n"
    << "  deadline_ms: " << num(dd.deadline_ms) << "\n"
    << "  stale_ms: " << num(dd.stale_ms) << "\n"
    << "  heartbeat_timeout_ms: " << num(dd.heartbeat_timeout_ms) << "\n"
    << "  ack_timeout_ms: " << num(dd.ack_timeout_ms) << "\n"
    << "  max_commands_per_s: " << num(dd.max_commands_per_s) << "\n"
    << "  command_burst: " << dd.command_burst << "\n";
  if (dd.security.enabled()) {
    // Absolute paths (parseConfig resolved them), so the file may live anywhere.
    const auto abs = [](const std::string& path) { return quoted(std::filesystem::absolute(path).string()); };
    y << "  security:\n"
      << "    identity_ca: " << abs(dd.security.identity_ca) << "\n"
      << "    identity_certificate: " << abs(dd.security.identity_certificate) << "\n"
      << "    private_key: " << abs(dd.security.private_key) << "\n"
      << "    permissions_ca: " << abs(dd.security.permissions_ca) << "\n"
      << "    governance: " << abs(dd.security.governance) << "\n"
      << "    permissions: " << abs(dd.security.permissions) << "\n";
  }
  return y.str();
}

}  // namespace lcdr::calibration
