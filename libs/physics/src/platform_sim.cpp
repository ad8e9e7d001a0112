#include "lcdr/physics/platform_sim.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <ode/ode.h>

#include "lcdr/tension/tension_solver.h"

namespace lcdr::physics {
namespace {

// ODE's global state, initialised once per process.
struct OdeLibrary {
  OdeLibrary() { dInitODE2(0); }
  ~OdeLibrary() { dCloseODE(); }
};

void ensureOde() { static OdeLibrary library; }

Eigen::Vector3d toEigen(const dReal* v) { return {v[0], v[1], v[2]}; }

}  // namespace

struct PlatformSim::Ode {
  dWorldID world = nullptr;
  dBodyID body = nullptr;
  ~Ode() {
    if (world != nullptr) dWorldDestroy(world);   // also destroys the body
  }
};

PlatformSim::PlatformSim(const config::LcdrConfig& config, config::CableModel cable_model)
    : config_(config),
      model_(config.robot),
      cable_model_(cable_model),
      m_(model_.numCables()),
      n_w_(model_.numWinches()),
      ode_(std::make_unique<Ode>()),
      rng_(static_cast<std::uint64_t>(config.sim.seed)) {
  control_dt_ = 1.0 / config.rates.control_rate_hz;
  substeps_ = static_cast<int>(std::lround(config.rates.physics_rate_hz / config.rates.control_rate_hz));
  if (substeps_ < 1) throw std::invalid_argument("PlatformSim: physics rate below control rate");

  radius_m_.resize(n_w_);
  inertia_.resize(n_w_);
  damping_.resize(n_w_);
  for (int w = 0; w < n_w_; ++w) {
    const auto& winch = config.robot.winches[static_cast<std::size_t>(w)];
    radius_m_[w] = winch.drum_radius_m;
    inertia_[w] = winch.drum_inertia_kgm2;
    damping_[w] = winch.drum_damping_nms;
  }
  const double delay_steps = config.sim.extra_delay_ms * 1e-3 / control_dt_;
  delay_steps_ = static_cast<int>(std::lround(delay_steps));
  if (std::abs(delay_steps - delay_steps_) > 1e-9) {
    throw std::invalid_argument("sim.extra_delay_ms must be a whole number of control periods (" +
                                std::to_string(control_dt_ * 1e3) + " ms), got " +
                                std::to_string(config.sim.extra_delay_ms));
  }
  ea_n_ = config.robot.cable_axial_stiffness_n;
  zeta_ = config.robot.cable_damping_ratio;
  // sim.encoder_zero_offset_m: empty (a config built in code) means none.
  enc_offset_m_.setZero(n_w_);
  const auto& offsets = config.sim.encoder_zero_offset_m;
  if (!offsets.empty()) {
    if (static_cast<int>(offsets.size()) != n_w_) {
      throw std::invalid_argument("PlatformSim: sim.encoder_zero_offset_m needs one value per winch (" +
                                  std::to_string(n_w_) + "), got " + std::to_string(offsets.size()));
    }
    for (int w = 0; w < n_w_; ++w) enc_offset_m_[w] = offsets[static_cast<std::size_t>(w)];
  }
  if (config.sim.encoder_fault && (config.sim.encoder_fault->winch < 0 || config.sim.encoder_fault->winch >= n_w_)) {
    throw std::invalid_argument("PlatformSim: sim.encoder_fault.winch must be a winch of the robot (1.." +
                                std::to_string(n_w_) + "), got " + std::to_string(config.sim.encoder_fault->winch + 1));
  }
  checkStability(config);

  ensureOde();
  ode_->world = dWorldCreate();
  const Eigen::Vector3d& g = model_.gravity();
  dWorldSetGravity(ode_->world, g.x(), g.y(), g.z());
  ode_->body = dBodyCreate(ode_->world);
  dMass mass;
  const Eigen::Vector3d& I = config.robot.inertia_kgm2;
  // Inertia about the centre of mass. ODE's body frame origin is the CoM G, so the body
  // sits at p_OG = p_OM + R r_g and the cables and the disturbance act at their points
  // relative to it: gravity at G then has the moment r_g x m g about M (Eq. 16).
  p_MG_ = config.robot.p_MG;
  dMassSetParameters(&mass, config.robot.mass_kg, 0, 0, 0, I.x(), I.y(), I.z(), 0, 0, 0);
  dBodySetMass(ode_->body, &mass);

  theta_.setZero(n_w_);
  theta_dot_.setZero(n_w_);
  free_offset_m_.setZero(m_);
  enc_ref_m_.setZero(n_w_);
  command_.cable_tension_n.setZero(m_);
  command_.winch_tension_n.setZero(n_w_);
  command_.winch_speed_ff_mps.setZero(n_w_);
  command_.winch_accel_ff_mps2.setZero(n_w_);
  l_.resize(3, m_);
  b_O_.resize(3, m_);
  tension_.setZero(m_);
  length_.setZero(m_);
  winch_sum_.setZero(n_w_);
  truth_.cable_tension_n.setZero(m_);
  reading_.length_m.setZero(n_w_);
  reading_.speed_mps.setZero(n_w_);
  reading_.tension_n.setZero(n_w_);

  const Eigen::Vector3d centre = 0.5 * (config.limits.workspace_min_m + config.limits.workspace_max_m);
  reset(centre, InitialTensions::kZero);
}

PlatformSim::~PlatformSim() = default;

void PlatformSim::checkStability(const config::LcdrConfig& config) const {
  // The stiffest cable is the shortest one anywhere in the workspace box (stiffness
  // EA / L). Semi-implicit Euler is stable for omega h < 2; ask omega h <= 0.5 for
  // accuracy, for the fastest of the two modes it drives: the drum (effective mass
  // J / r^2, all its cables in parallel) and the platform on all cables (mass m).
  double shortest = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d& lo = config.limits.workspace_min_m;
  const Eigen::Vector3d& hi = config.limits.workspace_max_m;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    shortest = std::min(shortest, model_.inverseKinematics(p).cable_lengths_m.minCoeff());
  }
  const double k_max = ea_n_ / shortest;
  double omega = std::sqrt(m_ * k_max / model_.massKg());
  if (cable_model_ == config::CableModel::kElastic) {
    for (int w = 0; w < n_w_; ++w) {
      const double cables = static_cast<double>(model_.winchCables()[static_cast<std::size_t>(w)].size());
      omega = std::max(omega, std::sqrt(cables * k_max * radius_m_[w] * radius_m_[w] / inertia_[w]));
    }
  }   // ideal cables are stiff only when braked (locked springs): the platform bound applies
  const double h = 1.0 / config.rates.physics_rate_hz;
  if (omega * h > 0.5) {
    throw std::invalid_argument(
        "rates.physics_rate_hz = " + std::to_string(config.rates.physics_rate_hz) +
        " is too low for the stiffest cable (EA / L = " + std::to_string(k_max) +
        " N/m, fastest mode " + std::to_string(omega) + " rad/s): need >= " +
        std::to_string(2.0 * omega) + " Hz for a stable simulation");
  }
}

bool PlatformSim::staticTensions(const Eigen::Vector3d& p_OM, Eigen::VectorXd& t) const {
  tension::TensionSolver solver(m_, config_.limits.t_min_n, config_.limits.t_max_n);
  return solver.solve(model_.wrenchMatrix(p_OM), model_.requiredWrench(Eigen::Vector3d::Zero()), t).ok();
}
void PlatformSim::reset(const Eigen::Vector3d& p_OM, InitialTensions initial) {
  if (!p_OM.allFinite()) throw std::invalid_argument("PlatformSim::reset: non-finite position");
  Eigen::VectorXd t0 = Eigen::VectorXd::Zero(m_);
  if (initial == InitialTensions::kStatic && !staticTensions(p_OM, t0)) {
    throw std::invalid_argument("PlatformSim::reset: no static tensions within limits at this position");
  }

  // The platform starts at the rotation its drums impose at p_OM: the identity for exact
  // parallelograms, the small R_OM(p_OM) of a surveyed geometry (docs/model.md §15).
  const Eigen::Matrix3d R0 = model_.platformRotation(p_OM);
  const Eigen::Vector3d p_OG = p_OM + R0 * p_MG_;
  dBodySetPosition(ode_->body, p_OG.x(), p_OG.y(), p_OG.z());
  const Eigen::Quaterniond q0(R0);
  const dQuaternion q_start = {q0.w(), q0.x(), q0.y(), q0.z()};
  dBodySetQuaternion(ode_->body, q_start);
  dBodySetLinearVel(ode_->body, 0, 0, 0);
  dBodySetAngularVel(ode_->body, 0, 0, 0);
  dBodySetForce(ode_->body, 0, 0, 0);
  dBodySetTorque(ode_->body, 0, 0, 0);

  // Drums at the matching lengths: each cable's free length l0 makes it carry its
  // initial tension, T = EA (L - l0) / l0  =>  l0 = EA L / (EA + T).
  const model::InverseKinematics ik = model_.inverseKinematics(p_OM);
  theta_.setZero();
  theta_dot_.setZero();
  for (int k = 0; k < m_; ++k) {
    free_offset_m_[k] = ea_n_ * ik.cable_lengths_m[k] / (ea_n_ + t0[k]);
  }
  // The encoder reads the drum's pay-out: the mean over the cables it winds of their free
  // length less their length offset delta_k (docs/model.md §15); the cables of a pair may
  // carry unequal tensions, hence unequal free lengths.
  const Eigen::VectorXd& delta = model_.cableLengthOffsets();
  for (int w = 0; w < n_w_; ++w) {
    const auto& cables = model_.winchCables()[static_cast<std::size_t>(w)];
    double sum = 0.0;
    for (int k : cables) sum += free_offset_m_[k] - delta[k];
    enc_ref_m_[w] = sum / static_cast<double>(cables.size());
  }

  command_.cable_tension_n = t0;
  model_.winchTensions(t0, command_.winch_tension_n);
  command_.winch_speed_ff_mps.setZero();
  command_.winch_accel_ff_mps2.setZero();
  // The delay line starts full of the initial command: it is what the drives held.
  commanded_ = command_;
  delay_line_.assign(static_cast<std::size_t>(delay_steps_), command_);
  delay_next_ = 0;
  braked_ = false;
  ideal_locked_ = false;
  f_ext_.setZero();
  tau_ext_.setZero();
  truth_.time_s = 0.0;
  enc_frozen_ = false;
  computeCableTensions();
  updateTruth();
}

void PlatformSim::setCommand(const ActuatorCommand& command) {
  if (command.cable_tension_n.size() != m_ || command.winch_tension_n.size() != n_w_ ||
      command.winch_speed_ff_mps.size() != n_w_ || command.winch_accel_ff_mps2.size() != n_w_) {
    throw std::invalid_argument("PlatformSim::setCommand: wrong sizes");
  }
  // Without a delay the command applies at once; with one it enters the delay line at the
  // next step() (assignments between equal sizes: no allocation).
  ActuatorCommand& target = delay_steps_ == 0 ? command_ : commanded_;
  target.cable_tension_n = command.cable_tension_n;
  target.winch_tension_n = command.winch_tension_n;
  target.winch_speed_ff_mps = command.winch_speed_ff_mps;
  target.winch_accel_ff_mps2 = command.winch_accel_ff_mps2;
}

void PlatformSim::shiftDelayLine() {
  if (delay_steps_ == 0) return;
  // The command set delay_steps_ steps ago applies now; the latest takes its place.
  ActuatorCommand& slot = delay_line_[static_cast<std::size_t>(delay_next_)];
  std::swap(command_, slot);
  slot.cable_tension_n = commanded_.cable_tension_n;
  slot.winch_tension_n = commanded_.winch_tension_n;
  slot.winch_speed_ff_mps = commanded_.winch_speed_ff_mps;
  slot.winch_accel_ff_mps2 = commanded_.winch_accel_ff_mps2;
  delay_next_ = (delay_next_ + 1) % delay_steps_;
}

void PlatformSim::setBraked(bool braked) {
  if (braked == braked_) return;
  braked_ = braked;
  theta_dot_.setZero();
  if (cable_model_ == config::CableModel::kIdeal) {
    if (braked) lockFreeLengths();
    ideal_locked_ = braked;
  }
}

void PlatformSim::lockFreeLengths() {
  // Ideal cables become springs whose free length keeps the current tension:
  // l0 = EA L / (EA + T), with the drums at theta = 0.
  computeCableTensions();
  for (int k = 0; k < m_; ++k) free_offset_m_[k] = ea_n_ * length_[k] / (ea_n_ + tension_[k]);
  theta_.setZero();
}

void PlatformSim::setDisturbance(const Eigen::Vector3d& f_n, const Eigen::Vector3d& tau_nm) {
  f_ext_ = f_n;
  tau_ext_ = tau_nm;
}

void PlatformSim::computeCableTensions() {
  const dReal* q = dBodyGetQuaternion(ode_->body);
  const Eigen::Matrix3d R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
  const dReal* p = dBodyGetPosition(ode_->body);
  const dReal* v = dBodyGetLinearVel(ode_->body);
  const dReal* w = dBodyGetAngularVel(ode_->body);
  const Eigen::Vector3d omega(w[0], w[1], w[2]);
  // The body is at G: p_OM = p_OG - R r_g, v_OM = v_OG - w x (R r_g) (exact for r_g = 0).
  const Eigen::Vector3d r_GO = R * p_MG_;
  const Eigen::Vector3d p_OM = Eigen::Vector3d(p[0], p[1], p[2]) - r_GO;
  const Eigen::Vector3d v_OM = Eigen::Vector3d(v[0], v[1], v[2]) - omega.cross(r_GO);
  p_OM_ = p_OM;
  const bool springs = cable_model_ == config::CableModel::kElastic || ideal_locked_;
  const double mass = model_.massKg();
  const auto& anchors = model_.anchors();
  const auto& attachments = model_.attachments();
  const auto& cable_winch = model_.cableWinch();
  for (int k = 0; k < m_; ++k) {
    const Eigen::Vector3d b = R * attachments.col(k);
    const Eigen::Vector3d l = p_OM + b - anchors.col(k);
    const double L = l.norm();
    b_O_.col(k) = b;
    l_.col(k) = l;
    length_[k] = L;
    if (!springs) {
      tension_[k] = std::max(0.0, command_.cable_tension_n[k]);   // cables cannot push
      continue;
    }
    const int wi = cable_winch[static_cast<std::size_t>(k)];
    const double l0 = free_offset_m_[k] + radius_m_[wi] * theta_[wi];
    if (!(L > l0)) {
      tension_[k] = 0.0;   // slack
      continue;
    }
    const double stiffness = ea_n_ / l0;
    const double damping = 2.0 * zeta_ * std::sqrt(stiffness * mass);
    const double L_dot = l.dot(v_OM + omega.cross(b)) / L;
    const double l0_dot = radius_m_[wi] * theta_dot_[wi];
    tension_[k] = std::max(0.0, stiffness * (L - l0) + damping * (L_dot - l0_dot));
  }
}

void PlatformSim::substep(double h) {
  computeCableTensions();
  const Eigen::Vector3d& p = p_OM_;
  for (int k = 0; k < m_; ++k) {
    if (tension_[k] == 0.0) continue;
    const double s = -tension_[k] / length_[k];   // force towards the anchor: -T l / L
    const auto l = l_.col(k);
    const auto b = b_O_.col(k);
    dBodyAddForceAtPos(ode_->body, s * l.x(), s * l.y(), s * l.z(), p[0] + b.x(), p[1] + b.y(), p[2] + b.z());
  }
  if (p_MG_.isZero(0.0)) {
    dBodyAddForce(ode_->body, f_ext_.x(), f_ext_.y(), f_ext_.z());
  } else {   // the disturbance force acts at M, its moment is about M
    dBodyAddForceAtPos(ode_->body, f_ext_.x(), f_ext_.y(), f_ext_.z(), p.x(), p.y(), p.z());
  }
  dBodyAddTorque(ode_->body, tau_ext_.x(), tau_ext_.y(), tau_ext_.z());

  if (cable_model_ == config::CableModel::kElastic && !braked_) {
    // J th_dd = r sum(T) - tau_motor - C th_d,
    // tau_motor = r T_set - J th_dd_ff - C th_d_ff   (setpoint + feedforward compensation).
    winch_sum_.setZero();
    const auto& cable_winch = model_.cableWinch();
    for (int k = 0; k < m_; ++k) winch_sum_[cable_winch[static_cast<std::size_t>(k)]] += tension_[k];
    for (int w = 0; w < n_w_; ++w) {
      const double r = radius_m_[w];
      const double tau_motor = r * command_.winch_tension_n[w] -
                               inertia_[w] * command_.winch_accel_ff_mps2[w] / r -
                               damping_[w] * command_.winch_speed_ff_mps[w] / r;
      const double theta_dd = (r * winch_sum_[w] - tau_motor - damping_[w] * theta_dot_[w]) / inertia_[w];
      theta_dot_[w] += h * theta_dd;
      theta_[w] += h * theta_dot_[w];
    }
  }
  dWorldStep(ode_->world, h);
  truth_.time_s += h;
}

void PlatformSim::step() {
  const double h = control_dt_ / substeps_;
  const double t_end = truth_.time_s + control_dt_;
  shiftDelayLine();
  for (int i = 0; i < substeps_; ++i) substep(h);
  truth_.time_s = t_end;   // no drift from summing h
  computeCableTensions();
  updateTruth();
}

void PlatformSim::updateTruth() {
  const dReal* q = dBodyGetQuaternion(ode_->body);
  truth_.q_OM = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  truth_.w_OM = toEigen(dBodyGetAngularVel(ode_->body));
  const Eigen::Vector3d r_GO = truth_.q_OM.toRotationMatrix() * p_MG_;   // G from M, in {O}
  truth_.p_OM = toEigen(dBodyGetPosition(ode_->body)) - r_GO;
  truth_.v_OM = toEigen(dBodyGetLinearVel(ode_->body)) - truth_.w_OM.cross(r_GO);
  truth_.cable_tension_n = tension_;
  truth_.f_ext_n = f_ext_;
  truth_.tau_ext_nm = tau_ext_;
}

bool PlatformSim::encoderFaultActive() const {
  const auto& f = config_.sim.encoder_fault;
  if (!f) return false;
  constexpr double kEps = 1e-9;   // sim time is a sum of periods: at_s = k periods lands on step k
  const double t = truth_.time_s;
  return t >= f->at_s - kEps && (f->duration_s <= 0.0 || t < f->at_s + f->duration_s - kEps);
}

const SensorReading& PlatformSim::sense() {
  const auto& sim = config_.sim;
  const bool fault_active = encoderFaultActive();
  const int fault_winch = sim.encoder_fault ? sim.encoder_fault->winch : -1;
  reading_.encoder_flagged = 0;
  const Eigen::Vector3d v = truth_.v_OM;
  const Eigen::Vector3d omega = truth_.w_OM;
  for (int w = 0; w < n_w_; ++w) {
    const auto& cables = model_.winchCables()[static_cast<std::size_t>(w)];
    const auto& winch = config_.robot.winches[static_cast<std::size_t>(w)];
    const double counts_per_m = winch.encoder_counts_per_rev / (2.0 * M_PI * radius_m_[w]);
    double length = 0.0, speed = 0.0, tension = 0.0;
    if (cable_model_ == config::CableModel::kElastic) {
      length = enc_ref_m_[w] + radius_m_[w] * theta_[w];   // pay-out from the drum angle
      speed = radius_m_[w] * theta_dot_[w];
    } else {
      // The winch's length s_w = L_k - delta_k, averaged over its cables.
      for (int k : cables) {
        const double L = length_[k];
        length += L - model_.cableLengthOffsets()[k];
        speed += l_.col(k).dot(v + omega.cross(b_O_.col(k))) / L;
      }
      length /= static_cast<double>(cables.size());
      speed /= static_cast<double>(cables.size());
    }
    for (int k : cables) tension += tension_[k];
    // Encoder: whole counts (plus noise in counts) of the length plus its zero offset.
    const bool faulty = fault_active && w == fault_winch;
    const bool jump = faulty && sim.encoder_fault->kind == config::EncoderFault::Kind::kJump;
    double counts = (length + enc_offset_m_[w] + (jump ? sim.encoder_fault->offset_m : 0.0)) * counts_per_m;
    if (sim.encoder_noise_counts > 0.0) counts += sim.encoder_noise_counts * normal_(rng_);
    if (sim.quantize_encoders) counts = std::round(counts);
    reading_.length_m[w] = counts / counts_per_m;
    reading_.speed_mps[w] = speed + (sim.speed_noise_mps > 0.0 ? sim.speed_noise_mps * normal_(rng_) : 0.0);
    reading_.tension_n[w] = tension + (sim.tension_noise_n > 0.0 ? sim.tension_noise_n * normal_(rng_) : 0.0);
    if (faulty && !jump) {   // stuck
      if (!enc_frozen_) {
        enc_frozen_ = true;
        enc_frozen_m_ = reading_.length_m[w];
      }
      reading_.length_m[w] = enc_frozen_m_;
      reading_.speed_mps[w] = 0.0;
    }
    if (jump && std::abs(sim.encoder_fault->offset_m) > kDriveEncoderStepLimitMps * control_dt_) {
      reading_.encoder_flagged |= 1u << w;
    }
  }
  if (!fault_active) enc_frozen_ = false;
  return reading_;
}

}  // namespace lcdr::physics
