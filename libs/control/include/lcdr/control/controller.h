// The LCDR controller (lcdr-model.md §6): feedback linearisation with PID (Eq. 19)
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
// Modes: DISABLED (zero tensions: the actuator layer brakes), HOLD (hold a point at rest:
// the last good estimate when HOLD began), TRACK (follow the trajectory). A stale or
// LOST estimate forces HOLD at the last good estimate, latched as a fault: it takes an
// explicit TRACK request (CONTROL_MODE) to leave it. A new trajectory starts tracking
// from an operator HOLD (not from a fault HOLD, nor from DISABLED).
// Feedforward: winch cable speed and acceleration along the trajectory (from the
// cable-length kinematics), so the actuator layer can compensate drum inertia.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/trajectory/piecewise_polynomial.h"

namespace lcdr::control {

enum class Mode : std::int8_t { kDisabled = 0, kHold = 1, kTrack = 2 };   // = cable_cmd_t.MODE_*
enum class SolveStatus : std::int8_t { kOk = 0, kSaturated = 1, kInfeasible = 2 };   // = SOLVE_*

const char* toString(Mode mode);

/// A pose estimate as the controller uses it.
struct Estimate {
  std::int64_t sensor_utime = 0;
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_OM = Eigen::Vector3d::Zero();
  bool healthy = true;   ///< false: LOST (DEGRADED counts as healthy: one winch excluded)
};

/// One control step's result, everything CABLE_CMD and CONTROLLER_STATUS carry.
struct Output {
  std::int64_t sensor_utime = 0;
  Mode mode = Mode::kHold;
  std::string mode_reason;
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

  /// A validated trajectory starting at start_utime (sensor clock).
  void setTrajectory(const trajectory::PiecewisePolynomial& trajectory, std::int64_t start_utime,
                     std::int64_t id);
  /// An operator mode request (CONTROL_MODE); `reason` is reported.
  void requestMode(Mode mode, const std::string& reason);
  /// Forces HOLD at the last good estimate because the estimate is stale (no estimate
  /// within rates.estimate_stale_ms); latched.
  void declareStale(const std::string& reason);

  /// One control step for `estimate` (Eq. 19, 22). Never throws.
  const Output& step(const Estimate& estimate);

  const Output& output() const { return out_; }
  Mode mode() const { return mode_; }
  bool faultLatched() const { return fault_latched_; }
  bool hasGoodEstimate() const { return have_good_; }
  const Eigen::Vector3d& lastGoodPosition() const { return last_good_p_; }
  std::int64_t staleSteps() const { return stale_steps_; }

 private:
  void enterHold(const Eigen::Vector3d& point, const std::string& reason, bool fault);
  void feedforward(const trajectory::Sample& desired);

  config::LcdrConfig config_;
  model::RobotModel model_;
  tension::TensionSolver solver_;
  Mode mode_ = Mode::kHold;
  std::string mode_reason_ = "start-up";
  bool fault_latched_ = false;
  bool hold_pending_ = true;            // HOLD point not chosen yet (no estimate yet)
  Eigen::Vector3d hold_point_ = Eigen::Vector3d::Zero();
  std::optional<trajectory::PiecewisePolynomial> trajectory_;
  std::int64_t trajectory_start_utime_ = 0;
  std::int64_t trajectory_id_ = 0;
  bool have_good_ = false;
  Eigen::Vector3d last_good_p_ = Eigen::Vector3d::Zero();
  std::int64_t last_utime_ = 0;
  bool have_last_utime_ = false;
  bool have_feasible_ = false;
  std::int64_t stale_steps_ = 0;
  Eigen::Vector3d integrator_ = Eigen::Vector3d::Zero();
  // Workspace (allocated once).
  model::Matrix6Xd W_;
  Eigen::VectorXd t_;
  Eigen::VectorXd t_feasible_;
  model::InverseKinematics ik_;
  Output out_;
};

}  // namespace lcdr::control
