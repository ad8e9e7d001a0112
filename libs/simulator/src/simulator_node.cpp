#include "lcdr/simulator/simulator_node.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/actuator/counters.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/sim_truth_t.hpp"

namespace lcdr::simulator {
namespace {

constexpr double kMaxDisturbanceForceN = 1e5;     // far beyond anything physical here
constexpr double kMaxDisturbanceTorqueNm = 1e4;
constexpr double kMaxDisturbanceDurationS = 1e6;
constexpr std::int64_t kLockstepResendUs = 50'000;   // lockstep: repeat an unanswered CABLE_STATE

bool finite3(const double v[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

double SimStats::realtimeFactor() const { return wall_s > 0.0 ? steps * control_period_s / wall_s : 0.0; }

SimulatorNode::SimulatorNode(const config::LcdrConfig& config, const SimOptions& options, lcmio::Node& node)
    : config_(config),
      options_(options),
      node_(node),
      sim_(config, options.cable_model),
      contract_(config, sim_.model()),
      disturbance_(options.disturbance),
      rejected_disturbances_(node.counters()["rejected_disturbances"]),
      republished_(node.counters()["republished_states"]),
      steps_counter_(node.counters()["steps"]),
      missed_counter_(node.counters()["missed_deadlines"]),
      overruns_counter_(node.counters()["overruns"]),
      watchdog_trips_counter_(node.counters()["watchdog_trips"]) {
  sim_.reset(options.start_pos, options.initial);
  startup_command_ = sim_.command();
  command_ = startup_command_;
  control_period_us_ = static_cast<std::int64_t>(std::llround(1e6 / config.rates.control_rate_hz));
  stats_.control_period_s = control_period_us_ * 1e-6;
  for (const char* c : {"rejected_cmds", "late_commands", "out_of_order_cmds", "refused_cmds", "missed_steps",
                        "watchdog_holds", "safe_stops", "latency_p50_us", "latency_p99_us", "latency_max_us",
                        "latency_window_p50_us", "latency_window_p99_us", "latency_window_max_us", "latency_samples"}) {
    node_.counters()[c];
  }
  node_.subscribe<cable_cmd_t>(channels::CABLE_CMD, [this](const cable_cmd_t& m) { onCommand(m); });
  node_.subscribe<sim_disturbance_t>(channels::SIM_DISTURBANCE,
                                     [this](const sim_disturbance_t& m) { onDisturbance(m); });
}

std::int64_t SimulatorNode::utime() const { return step_utime_us_; }

bool SimulatorNode::finished() const {
  return options_.duration_s > 0.0 && sim_.time() >= options_.duration_s - 1e-9;
}

void SimulatorNode::onCommand(const cable_cmd_t& cmd) {
  const std::int64_t mono = lcmio::monotonicUtime();
  const actuator::ActuatorContract::Decision d = last_decision_ = contract_.offer(cmd, utime());
  if (d == actuator::ActuatorContract::Decision::kRejected) {
    node_.setError(contract_.lastRejection());
    return;
  }
  latency_.answered(cmd.sensor_utime, mono);
  if (cmd.sensor_utime == step_utime_us_) have_fresh_command_ = true;   // lockstep: the step is answered
}

std::string SimulatorNode::validateDisturbance(const sim_disturbance_t& msg) {
  if (msg.clear) return "";
  if (!finite3(msg.force_n) || !finite3(msg.torque_nm) || !std::isfinite(msg.duration_s)) {
    return "SIM_DISTURBANCE rejected: non-finite value";
  }
  for (int i = 0; i < 3; ++i) {
    if (std::abs(msg.force_n[i]) > kMaxDisturbanceForceN) return "SIM_DISTURBANCE rejected: force out of range";
    if (std::abs(msg.torque_nm[i]) > kMaxDisturbanceTorqueNm) return "SIM_DISTURBANCE rejected: torque out of range";
  }
  if (msg.duration_s > kMaxDisturbanceDurationS) return "SIM_DISTURBANCE rejected: duration out of range";
  return "";
}

void SimulatorNode::onDisturbance(const sim_disturbance_t& msg) {
  const std::string why = validateDisturbance(msg);
  if (!why.empty()) {
    ++rejected_disturbances_;
    node_.setError(why);
    return;
  }
  if (msg.clear) {
    disturbance_.reset();
    return;
  }
  disturbance_ = disturbanceFrom(msg, step_utime_us_);
}

Disturbance disturbanceFrom(const sim_disturbance_t& msg, std::int64_t now_utime) {
  Disturbance d;
  d.start_s = std::max(msg.start_utime, now_utime) * 1e-6;   // a past start means now
  d.duration_s = msg.duration_s;
  d.force_n = Eigen::Vector3d(msg.force_n[0], msg.force_n[1], msg.force_n[2]);
  d.torque_nm = Eigen::Vector3d(msg.torque_nm[0], msg.torque_nm[1], msg.torque_nm[2]);
  return d;
}

void applyDisturbance(const std::optional<Disturbance>& d, physics::PlatformSim& sim) {
  const double t = sim.time();
  if (d && t >= d->start_s - 1e-9 && (d->duration_s <= 0.0 || t < d->start_s + d->duration_s - 1e-9)) {
    sim.setDisturbance(d->force_n, d->torque_nm);
  } else {
    sim.setDisturbance(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  }
}

void fillTruth(const physics::PlatformSim& sim, std::int64_t utime, sim_truth_t& t) {
  const physics::Truth& truth = sim.truth();
  t.utime = utime;
  for (int i = 0; i < 3; ++i) {
    t.position_m[i] = truth.p_OM[i];
    t.velocity_mps[i] = truth.v_OM[i];
    t.angular_velocity_radps[i] = truth.w_OM[i];
    t.external_force_n[i] = truth.f_ext_n[i];
    t.external_torque_nm[i] = truth.tau_ext_nm[i];
  }
  t.orientation_wxyz[0] = truth.q_OM.w();
  t.orientation_wxyz[1] = truth.q_OM.x();
  t.orientation_wxyz[2] = truth.q_OM.y();
  t.orientation_wxyz[3] = truth.q_OM.z();
  const int m = sim.model().numCables();
  t.num_cables = static_cast<std::int16_t>(m);
  t.tension_n.assign(truth.cable_tension_n.data(), truth.cable_tension_n.data() + m);
}

void SimulatorNode::applyInputs() {
  sim_.setBraked(contract_.brakesOn());
  const actuator::Setpoint* sp = nullptr;
  if (contract_.following()) sp = &contract_.applied();
  if (contract_.braking()) sp = &contract_.stopSetpoint(sensed_length_m_, sensed_speed_mps_);
  if (sp) {
    command_.cable_tension_n = sp->cable_tension_n;
    command_.winch_tension_n = sp->winch_tension_n;
    command_.winch_speed_ff_mps = sp->winch_speed_ff_mps;
    command_.winch_accel_ff_mps2 = sp->winch_accel_ff_mps2;
    sim_.setCommand(command_);
  } else if (contract_.state() == actuator::ActuatorContract::State::kStartup) {
    sim_.setCommand(startup_command_);
  }
  applyDisturbance(disturbance_, sim_);
  using S = actuator::ActuatorContract::State;
  const bool degraded = contract_.state() == S::kHolding || contract_.state() == S::kStopping;
  node_.setState(degraded ? heartbeat_t::STATE_DEGRADED : heartbeat_t::STATE_RUNNING);
  if (contract_.stopping()) node_.setError("actuator safe stop: no valid CABLE_CMD (latched: a HOLD for the current sample resumes)");
}

void SimulatorNode::updateCounters() {
  auto& n = node_.counters();
  n["rejected_cmds"] = contract_.rejected();
  n["missed_steps"] = contract_.missedSteps();
  actuator::reportCounters(contract_, latency_, n);
}

void SimulatorNode::publishStep() {
  const physics::SensorReading& r = sim_.sense();
  const int n_w = sim_.model().numWinches();
  sensed_length_m_ = r.length_m;   // same sizes after the first step: no allocation
  sensed_speed_mps_ = r.speed_mps;
  contract_.sampleTaken(step_utime_us_);

  // The messages are members: after the first step their arrays have capacity and the
  // 1 kHz loop allocates nothing here.
  cable_state_t& state = last_state_;
  state.utime = step_utime_us_;
  state.source = cable_state_t::SOURCE_SIMULATOR;
  state.actuator_mode = contract_.actuatorMode();
  state.num_winches = static_cast<std::int16_t>(n_w);
  state.length_m.assign(r.length_m.data(), r.length_m.data() + n_w);
  state.speed_mps.assign(r.speed_mps.data(), r.speed_mps.data() + n_w);
  state.tension_n.assign(r.tension_n.data(), r.tension_n.data() + n_w);
  // The setpoint the step just taken ran with (after sim.extra_delay_ms); a locked drum's
  // tension nothing sets.
  const Eigen::VectorXd& setpoint = sim_.command().winch_tension_n;
  if (sim_.braked() || setpoint.size() != n_w) {
    state.setpoint_tension_n.assign(static_cast<std::size_t>(n_w), 0.0);
  } else {
    state.setpoint_tension_n.assign(setpoint.data(), setpoint.data() + n_w);
  }
  state.fault.assign(static_cast<std::size_t>(n_w), contract_.faultBits());
  for (int w = 0; w < n_w; ++w) {
    const double cap = config_.limits.t_max_n * sim_.model().winchCables()[static_cast<std::size_t>(w)].size();
    if (r.tension_n[w] > cap) state.fault[static_cast<std::size_t>(w)] |= cable_state_t::FAULT_OVERLOAD;
    // An encoder fault the simulated drive can see (sim.encoder_fault, physics/platform_sim.h).
    if (r.encoder_flagged & (1u << w)) state.fault[static_cast<std::size_t>(w)] |= cable_state_t::FAULT_ENCODER;
  }
  state.drive_state.assign(static_cast<std::size_t>(n_w), cable_state_t::DRIVE_NONE);
  state.rejected_cmds = static_cast<std::int32_t>(contract_.rejected());
  state.missed_deadlines = static_cast<std::int32_t>(contract_.missedSteps());
  node_.publish(channels::CABLE_STATE, state);
  latency_.published(step_utime_us_, lcmio::monotonicUtime());

  fillTruth(sim_, step_utime_us_, truth_msg_);
  node_.publish(channels::SIM_TRUTH, truth_msg_);
}

void SimulatorNode::start() {
  node_.setState(heartbeat_t::STATE_RUNNING);
  node_.publishHeartbeat();
  have_fresh_command_ = false;
  publishStep();
}

void SimulatorNode::stepOnce() {
  have_fresh_command_ = false;
  applyInputs();
  sim_.step();
  step_utime_us_ += control_period_us_;
  contract_.latch(step_utime_us_);   // boundary k+1: the answer to sample k applies from here
  ++stats_.steps;
  steps_counter_ = stats_.steps;
  missed_counter_ = stats_.missed_deadlines;
  overruns_counter_ = stats_.overruns;
  watchdog_trips_counter_ = contract_.safeStops();
  publishStep();
  if (stats_.steps % 100 == 0) updateCounters();
}

void SimulatorNode::advance() {
  if (!have_fresh_command_) ++stats_.missed_deadlines;
  stepOnce();
  node_.heartbeatIfDue(config_.rates.heartbeat_rate_hz);
}

SimStats SimulatorNode::run() {
  // The loop's parts (lcmio::NodeLoop), with the simulator's own pacing: lockstep waits for
  // the answer to each sample, real time for the next period boundary.
  lcmio::NodeLoop loop(node_, config_.rates.heartbeat_rate_hz);
  const std::int64_t start_mono = lcmio::monotonicUtime();
  start();
  actuator::Pacer pacer(control_period_us_, lcmio::monotonicUtime());
  const std::int64_t timeout_us = static_cast<std::int64_t>(options_.lockstep_timeout_ms * 1000.0);

  while (loop.running() && !finished()) {
    if (options_.mode == TimeMode::kLockstep) {
      const std::int64_t deadline = lcmio::monotonicUtime() + timeout_us;
      std::int64_t resend = lcmio::monotonicUtime() + kLockstepResendUs;
      while (!have_fresh_command_ && loop.running()) {
        const std::int64_t now = lcmio::monotonicUtime();
        if (now >= deadline) {
          ++stats_.missed_deadlines;
          break;
        }
        if (now >= resend) {
          // Nobody answered yet (e.g. the chain is still starting, or the message was
          // lost): say it again. Receivers key on utime, so a repeat is harmless.
          node_.publish(channels::CABLE_STATE, last_state_);
          ++republished_;
          resend = now + kLockstepResendUs;
        }
        loop.waitUntil(std::min(deadline, resend));
        loop.heartbeatIfDue();
      }
    } else {
      while (lcmio::monotonicUtime() < pacer.next()) loop.waitUntil(pacer.next());
      if (pacer.served(lcmio::monotonicUtime())) ++stats_.overruns;
    }
    stepOnce();
    loop.heartbeatIfDue();
  }
  // Take what is still queued (e.g. the answer to the last step) so counters are final.
  loop.drain();
  updateCounters();
  stats_.wall_s = (lcmio::monotonicUtime() - start_mono) * 1e-6;
  loop.finish();
  return stats_;
}

}  // namespace lcdr::simulator
