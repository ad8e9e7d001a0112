// The LCDR controller (docs/model.md §6): feedback linearisation with PID (Eq. 19)
// and the optimal positive tension distribution (Eq. 22).
//
// Each step, at the sensor time t of a pose estimate (p, v):
//   X_d, Xd_d, Xdd_d  from the active trajectory at t (TRACK), or the hold point at rest
//   E = X_d - p,  Ed = Xd_d - v
//   a = Xdd_d + Kd Ed + Kp E + Ki int(E) dt                                    (Eq. 19)
//   w = [ m (a - g) ; -r_g x m g ]                                            (Eq. 16)
//   t = argmin sum t_k^2  s.t.  W(p) t = w,  t_min <= t <= t_max              (Eq. 22)
// so that the closed loop is Edd + Kd Ed + Kp E + Ki int E = 0 (Eq. 21).
//
// Anti-windup: the integrator only integrates while the tension solve is OK (not
// saturated or infeasible), and is clamped to control.integrator_limit_ms per axis.
// On INFEASIBLE the last feasible tensions are kept and the status says so.
//
// Modes: DISABLED (zero tensions: the actuator layer stops), HOLD (come to rest and stay),
// TRACK (follow the trajectory). The reference is always a trajectory: the mission's in
// TRACK; in HOLD a stop (PiecewisePolynomial::stopFrom) that starts at the current setpoint
// with its velocity and acceleration and ends at rest within limits.max_accel_mps2, so
// entering HOLD never jumps and every cable stays within [t_min, t_max] as long as the
// tension solve is feasible. A fault stop (stop(reason, true)) is latched: new trajectories are
// refused (with the reason) until an explicit TRACK request acknowledges it. TRACK never
// resumes an old trajectory: it holds the current setpoint at rest until a new trajectory
// arrives, and a new trajectory is refused if its setpoint now is further than
// control.max_setpoint_jump_m from the current one (the planner plans from the current
// estimate, so a fresh path starts where the platform is). See docs/architecture.md.
//
// Delay: the actuator layer applies the command for sample k over step k+1 -> k+2; the
// controller predicts the state control.actuation_delay_ms after the sample (with the last
// commanded acceleration) and takes the reference at that time.
// Feedback: each step gets a position and velocity from the node, tagged with where they
// came from (the estimator, the controller's own kinematics of the sample, or an
// extrapolation); the control law is the same, the source is reported.
// Feedforward: winch cable speed and acceleration along the trajectory (from the
// cable-length kinematics), so the actuator layer can compensate drum inertia.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/cable_bounds.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/trajectory/piecewise_polynomial.h"

namespace lcdr::control {

enum class Mode : std::int8_t { kDisabled = 0, kHold = 1, kTrack = 2 };   // = cable_cmd_t.MODE_*
enum class SolveStatus : std::int8_t { kOk = 0, kSaturated = 1, kInfeasible = 2 };   // = SOLVE_*

const char* toString(Mode mode);

/// Where the feedback of a step comes from.
enum class Feedback : std::int8_t {
  kEstimator = 0,     ///< POSE_ESTIMATE of this sample
  kKinematics = 1,    ///< the controller's own estimate of the sample (degraded; ControllerNode)
  kExtrapolated = 2,  ///< the last feedback moved on by its velocity (no usable sample)
};
const char* toString(Feedback feedback);

/// A pose estimate as the controller uses it.
struct Estimate {
  std::int64_t sensor_utime = 0;
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_OM = Eigen::Vector3d::Zero();
  bool healthy = true;   ///< false: no usable position (hold the last good one at rest)
  Feedback source = Feedback::kEstimator;
};

/// One control step's result, everything CABLE_CMD and CONTROLLER_STATUS carry.
struct Output {
  std::int64_t sensor_utime = 0;
  Mode mode = Mode::kHold;
  std::string mode_reason;
  Feedback feedback = Feedback::kEstimator;
  std::int64_t trajectory_id = 0;
  Eigen::Vector3d p_desired = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_estimated = Eigen::Vector3d::Zero();
  Eigen::Vector3d error = Eigen::Vector3d::Zero();        ///< E = X_d - X
  Eigen::Vector3d integrator = Eigen::Vector3d::Zero();   ///< int E dt [m s]
  Eigen::Vector3d a_command = Eigen::Vector3d::Zero();    ///< Eq. 19
  SolveStatus solve_status = SolveStatus::kOk;
  Eigen::VectorXd cable_tension_n;      ///< per cable
  Eigen::VectorXd winch_tension_n;      ///< per winch (sum of its cables)
  Eigen::VectorXd winch_speed_ff_mps;   ///< per winch
  Eigen::VectorXd winch_accel_ff_mps2;  ///< per winch
  double min_tension_n = 0.0, max_tension_n = 0.0;
  double solve_time_us = 0.0;
};

class Controller {
 public:
  /// Throws std::invalid_argument if the robot is not one the tension solver handles.
  explicit Controller(const config::LcdrConfig& config);

  /// A validated trajectory starting at start_utime (sensor clock). Returns "" if it is
  /// now the reference, else why it was refused (fault latched, DISABLED, or a jump).
  std::string setTrajectory(const trajectory::PiecewisePolynomial& trajectory, std::int64_t start_utime,
                            std::int64_t id);
  /// An operator mode request (CONTROL_MODE); `reason` is reported.
  void requestMode(Mode mode, const std::string& reason);
  /// Comes to rest on a smooth path from the current setpoint (HOLD); `fault` latches it.
  void stop(const std::string& reason, bool fault);

  /// One control step for `estimate` (Eq. 19, 22). Never throws.
  const Output& step(const Estimate& estimate);

  const Output& output() const { return out_; }
  Mode mode() const { return mode_; }
  bool faultLatched() const { return fault_latched_; }
  bool hasGoodEstimate() const { return have_good_; }
  const Eigen::Vector3d& lastGoodPosition() const { return last_good_p_; }
  /// The setpoint of the last step (position, velocity, acceleration), at rest before any.
  const trajectory::Sample& setpoint() const { return setpoint_; }

 private:
  void feedforward(const trajectory::Sample& desired);
  trajectory::Sample referenceAt(std::int64_t utime) const;

  config::LcdrConfig config_;
  model::RobotModel model_;
  tension::TensionSolver solver_;
  tension::CableBounds bounds_;   // [t_min, t_max], pair cables raised for the CoM uncertainty
  // Feedforward of a robot that is not a parallelogram: ds/dt = J v, d2s/dt2 = J a + (dJ/dt) v.
  Eigen::MatrixX3d J_ff_, J_plus_, J_minus_;
  std::int64_t delay_us_ = 0;           // control.actuation_delay_ms
  Mode mode_ = Mode::kHold;
  std::string mode_reason_ = "start-up";
  bool fault_latched_ = false;
  bool hold_pending_ = true;            // no setpoint yet (no estimate yet): hold the first one
  trajectory::Sample setpoint_;         // the last step's desired state
  // The reference: the mission's trajectory (TRACK) or a stop (HOLD); none: hold setpoint_.
  std::optional<trajectory::PiecewisePolynomial> reference_;
  std::int64_t reference_start_utime_ = 0;
  std::int64_t trajectory_id_ = 0;      // the mission trajectory being tracked, 0 = none
  bool have_good_ = false;
  Eigen::Vector3d last_good_p_ = Eigen::Vector3d::Zero();
  std::int64_t last_utime_ = 0;
  bool have_last_utime_ = false;
  bool have_feasible_ = false;
  Eigen::Vector3d integrator_ = Eigen::Vector3d::Zero();
  // The acceleration the platform is expected to have under the last command: Eq. 19 without
  // its integral term (the delay prediction in step()).
  Eigen::Vector3d a_expected_ = Eigen::Vector3d::Zero();
  // The low-passed feedback Kd Ed + Kp E (control.feedback_lowpass_hz); unset: start from the
  // next step's unfiltered value.
  Eigen::Vector3d feedback_ = Eigen::Vector3d::Zero();
  bool has_feedback_ = false;
  // Workspace (allocated once).
  model::Matrix6Xd W_;
  Eigen::VectorXd t_;
  Eigen::VectorXd t_feasible_;
  model::InverseKinematics ik_;
  Output out_;
};

}  // namespace lcdr::control
