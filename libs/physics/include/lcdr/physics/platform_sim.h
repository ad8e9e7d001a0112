// The physical LCDR in the Open Dynamics Engine: the platform is a free 6-DOF rigid
// body (mass and inertia of Table 1), the cables act on it at their own attachment
// points, so wrong moments show up as rotation, as on the real robot.
//
// Cable models (config sim.cable_model):
//   ideal    the paper's ADAMS set-up: cable k pulls with exactly its commanded
//            tension max(0, t_k) along its current line (attachment -> anchor).
//   elastic  the physical robot: 6 drums (inertia J, viscous damping C of Table 1, radius
//            r) driven by a motor torque tau = r T_set - J th_dd_ff - C th_d_ff (winch
//            tension setpoint plus the CABLE_CMD feedforward), the two cables of an upper
//            pair wound on one drum. Each cable is a unilateral spring-damper: with free
//            length l0 = c_k + r theta_w (paid out by the drum), stiffness EA / l0 and
//            damping 2 zeta sqrt(k m), its tension is max(0, k (L - l0) + c (Ld - l0d))
//            while L > l0, else 0 (slack, never pushing).
// Brakes (DISABLED commanded, drives not enabled): each drum is locked; in the ideal model the cables
// then become elastic springs with their free lengths locked at the braking instant.
//
// Centre of mass (robot.com_offset_m, r_g from M in {m}): the ODE body sits at G, so gravity
// acting at G has the moment r_g x m g about M that the controller's required wrench
// (Eq. 16) balances; truth reports M. The external disturbance force acts at M.
// Extra actuator delay (sim.extra_delay_ms, whole control periods): a command set before
// step k applies from step k + extra_delay_ms / period on (a delay line, filled with the
// initial command at reset()); 0 applies it at once.
//
// Integration: one step() advances one control period (1 / rates.control_rate_hz) in
// rates.physics_rate_hz / control_rate_hz sub-steps; cable forces are recomputed at
// every sub-step and ODE integrates the body (dWorldStep), the drums are integrated
// with the same semi-implicit Euler scheme. Deterministic: the same inputs and seed give
// bit-identical results.
//
// Sensors (sense()): drum encoders quantised to whole counts (optional Gaussian noise
// in counts), cable speed r * theta_dot, measured tension per winch (sum of its cables,
// optional noise). In the ideal model the encoder reads the winch's geometric length.
// Every reading is shifted by the winch's sim.encoder_zero_offset_m (a robot whose
// encoder zeros differ from what its config assumes).
// A faulty encoder (sim.encoder_fault, config::EncoderFault), applied in sense() from sim time
// at_s for duration_s (0: to the end), so every front end (CABLE_STATE, emulated drives) and
// both time modes see the same faulty readings at the same steps:
//   stuck  the reading of the first sense() at or after at_s is repeated, the speed (measured
//          from the same encoder) reads 0. Not flagged: a frozen count looks like a winch at
//          rest, which no drive can tell from a fault.
//   jump   offset_m is added to the reading (before quantisation: whole counts). Flagged
//          (SensorReading::encoder_flagged, the drive's FAULT_ENCODER) when the step is beyond
//          what the drum can do in one sample (kDriveEncoderStepLimitMps): the drive's encoder
//          monitoring sees a count change its motor cannot make, and keeps the error until the
//          fault ends. A smaller jump goes unflagged: the estimator's residual test is left.
// Afterwards the encoder reads true again. No random draw is added or skipped: the noise of
// every other reading is that of the run without the fault.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"

namespace lcdr::physics {

/// What the actuators are told to do (from a validated CABLE_CMD).
struct ActuatorCommand {
  Eigen::VectorXd cable_tension_n;     ///< per cable (ideal model)
  Eigen::VectorXd winch_tension_n;     ///< per winch setpoint (elastic model)
  Eigen::VectorXd winch_speed_ff_mps;  ///< per winch feedforward cable speed
  Eigen::VectorXd winch_accel_ff_mps2; ///< per winch feedforward cable acceleration
};

/// Ground truth, for SIM_TRUTH (never seen by the control stack).
struct Truth {
  double time_s = 0.0;
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_OM = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_OM = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_OM = Eigen::Vector3d::Zero();   ///< angular velocity in {O} [rad/s]
  Eigen::VectorXd cable_tension_n;                  ///< true per-cable tensions
  Eigen::Vector3d f_ext_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d tau_ext_nm = Eigen::Vector3d::Zero();
};

/// What the drives measure, for CABLE_STATE.
struct SensorReading {
  Eigen::VectorXd length_m;    ///< per winch, from the encoder
  Eigen::VectorXd speed_mps;   ///< per winch, + = paying out
  Eigen::VectorXd tension_n;   ///< per winch
  std::uint32_t encoder_flagged = 0;   ///< bit w: the drive reports winch w's encoder faulty (FAULT_ENCODER)
};

enum class InitialTensions {
  kZero,     ///< no tension: the platform falls unless commanded
  kStatic,   ///< the minimum-norm static-hold tensions at the start pose (Eq. 22)
};

class PlatformSim {
 public:
  /// A jump in an encoder reading faster than this (offset / control period) is flagged by
  /// the simulated drive: 5 m/s of cable is five times the path speed limit of the default
  /// config; no drum of the robot turns that fast.
  static constexpr double kDriveEncoderStepLimitMps = 5.0;

  /// Throws std::invalid_argument on an unusable configuration.
  PlatformSim(const config::LcdrConfig& config, config::CableModel cable_model);
  ~PlatformSim();
  PlatformSim(const PlatformSim&) = delete;
  PlatformSim& operator=(const PlatformSim&) = delete;

  /// Puts the platform at rest at p_OM (no rotation), drums at the matching lengths,
  /// and holds `initial` tensions as the command. Time restarts at 0. Throws
  /// std::invalid_argument if kStatic is asked where no static tensions exist.
  void reset(const Eigen::Vector3d& p_OM, InitialTensions initial);

  /// The command held (zero-order) until the next one (after sim.extra_delay_ms). Sizes must
  /// match the model.
  void setCommand(const ActuatorCommand& command);
  /// The command that applies now (with a delay: the one set extra_delay_ms ago).
  const ActuatorCommand& command() const { return command_; }

  /// Brakes on: drums locked (see the header comment). Off: torque control resumes.
  void setBraked(bool braked);
  bool braked() const { return braked_; }

  /// External force and moment (about M) on the platform, in {O}, until changed.
  void setDisturbance(const Eigen::Vector3d& f_n, const Eigen::Vector3d& tau_nm);

  /// Advances one control period.
  void step();

  const Truth& truth() const { return truth_; }
  /// Reads the sensors (advances the noise generator when noise is configured).
  const SensorReading& sense();

  double time() const { return truth_.time_s; }
  double controlPeriod() const { return control_dt_; }
  int substeps() const { return substeps_; }
  config::CableModel cableModel() const { return cable_model_; }
  const model::RobotModel& model() const { return model_; }

  /// Static-hold tensions (Eq. 22 at rest) at p_OM within [t_min, t_max] for every cable;
  /// returns false if infeasible. Not the controller's pair margins (tension::CableBounds):
  /// the elastic start cuts each cable to its start tension, and a pair cut to unequal
  /// tensions would keep unequal free lengths for the whole run, which no real drum has
  /// (lcdr-calibrate then missed the encoder zeros by 0.016-0.025 mm).
  bool staticTensions(const Eigen::Vector3d& p_OM, Eigen::VectorXd& t) const;

 private:
  // Throws std::invalid_argument if the sub-step is too long for the stiffest cable.
  void checkStability(const config::LcdrConfig& config) const;
  void substep(double h);
  void computeCableTensions();
  void lockFreeLengths();
  void updateTruth();
  void shiftDelayLine();

  config::LcdrConfig config_;
  model::RobotModel model_;
  config::CableModel cable_model_;
  int m_ = 0;   // cables
  int n_w_ = 0; // winches
  double control_dt_ = 0.0;
  int substeps_ = 1;

  struct Ode;
  std::unique_ptr<Ode> ode_;

  // Drum state (elastic model, or braked ideal model).
  Eigen::VectorXd theta_, theta_dot_;    // drum angle [rad] and rate, per winch
  Eigen::VectorXd free_offset_m_;        // c_k: free length = c_k + r_w theta_w
  Eigen::VectorXd radius_m_, inertia_, damping_;
  Eigen::VectorXd enc_ref_m_;            // encoder zero: length read at theta = 0
  Eigen::VectorXd enc_offset_m_;         // sim.encoder_zero_offset_m: added to every reading
  bool encoderFaultActive() const;       // sim.encoder_fault applies at the current time
  bool enc_frozen_ = false;              // stuck encoder: its reading is frozen ...
  double enc_frozen_m_ = 0.0;            // ... at this value
  double ea_n_ = 0.0, zeta_ = 0.0;

  Eigen::Vector3d p_MG_ = Eigen::Vector3d::Zero();   // r_g: CoM from M, in {m}
  Eigen::Vector3d p_OM_ = Eigen::Vector3d::Zero();   // M at the last computeCableTensions()

  ActuatorCommand command_;                  // what applies now
  ActuatorCommand commanded_;                // the latest setCommand() (with a delay)
  std::vector<ActuatorCommand> delay_line_;  // delay_steps_ commands, oldest at delay_next_
  int delay_steps_ = 0;
  int delay_next_ = 0;
  bool braked_ = false;
  bool ideal_locked_ = false;   // ideal model braked: springs with locked free lengths
  Eigen::Vector3d f_ext_ = Eigen::Vector3d::Zero(), tau_ext_ = Eigen::Vector3d::Zero();

  // Per-step scratch (allocated once).
  Eigen::Matrix3Xd l_;          // cable vectors
  Eigen::Matrix3Xd b_O_;        // attachment points from M in {O}
  Eigen::VectorXd tension_;     // current cable tensions
  Eigen::VectorXd length_;      // current cable lengths |l_k|
  Eigen::VectorXd winch_sum_;   // sum of tensions per winch
  Truth truth_;
  SensorReading reading_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace lcdr::physics
