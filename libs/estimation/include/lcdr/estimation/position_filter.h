// Kalman filter on the platform's motion, driven by the acceleration the measured cable
// tensions give (docs/model.md §10, step 6; docs/stability.md, "The velocity filter").
//
// State x = [p ; v ; d] (9), in {O}: position and velocity of M, and d [m/s^2], the acceleration
// the tensions do not explain (an external force, a mass or centre-of-mass error, a wrong
// tension offset). The platform accelerates with a + d, where a is the
// acceleration computed from the measured tensions (an input, known with covariance Q_a) and
// d follows a random walk of intensity sigma_d^2 per axis (the "Wiener process acceleration"
// model for d). Between two samples dt apart, with a held over the interval:
//
//   x_k+1 = F x_k + G a,   F = [I dt I dt^2/2 I ; 0 I dt I ; 0 0 I],   G = [dt^2/2 I ; dt I ; 0]
//   Q     = G Q_a G^T + sigma_d^2 [dt^5/20 I  dt^4/8 I  dt^3/6 I ;
//                                  dt^4/8 I   dt^3/3 I  dt^2/2 I ;
//                                  dt^3/6 I   dt^2/2 I  dt I     ]
//
// (Bar-Shalom, Li, Kirubarajan 2001, §6.2.3 and §6.3.3). Without an input (a = 0, Q_a = 0) it
// is the constant-acceleration filter of the same book. The measurement is a position fix
// z = p + noise with the 3 x 3 covariance R of the least-squares fit (H = [I 0 0]); the update
// uses the Joseph form, which keeps P symmetric positive definite in floating point.
//
// Why an input: a filter that treats the whole acceleration as noise must be fast to follow
// the platform, and a fast filter passes the cables' dynamics into the controller's derivative
// term; only a narrow band of its process noise kept the elastic loop stable. With the
// tensions' acceleration as input the velocity follows the motion at every frequency the
// tensions act at, and only the slow unexplained part d is left to the position fixes.
//
// Fixed-size Eigen throughout: nothing allocates.
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace lcdr::estimation {

class PositionFilter {
 public:
  using Vector9d = Eigen::Matrix<double, 9, 1>;
  using Matrix9d = Eigen::Matrix<double, 9, 9>;

  /// disturbance_walk: sigma_d, the random walk of d per axis [m/s^2 / sqrt(s)], > 0.
  /// initial_speed_sigma, initial_disturbance_sigma: std devs of v [m/s] and d [m/s^2] at
  /// initialisation, > 0. Throws std::invalid_argument otherwise.
  PositionFilter(double disturbance_walk, double initial_speed_sigma_mps, double initial_disturbance_sigma_mps2);

  /// Changes sigma_d for the predictions from now on (> 0 and finite; otherwise ignored).
  void setDisturbanceWalk(double disturbance_walk) {
    if (disturbance_walk > 0.0 && disturbance_walk < 1e300) sigma_d_ = disturbance_walk;
  }
  double disturbanceWalk() const { return sigma_d_; }

  /// Forgets everything; the next fix initialises the filter.
  void reset();
  bool initialised() const { return initialised_; }
  /// utime of the state [us].
  std::int64_t utime() const { return utime_; }

  /// Starts at the fix z (covariance R) with zero velocity and zero d, of the initial std devs.
  void initialise(std::int64_t utime, const Eigen::Vector3d& z, const Eigen::Matrix3d& R);

  /// Propagates the state to `utime` with the input acceleration `accel` held since the
  /// state's time, of covariance accel_cov (symmetric positive semi-definite). A utime at or
  /// before the state's leaves the state unchanged. Requires initialised().
  void predict(std::int64_t utime, const Eigen::Vector3d& accel_mps2, const Eigen::Matrix3d& accel_cov);
  /// The same without an input (a = 0, Q_a = 0).
  void predict(std::int64_t utime);

  /// Fuses a position fix z with covariance R (symmetric positive definite) at the
  /// state's time. Returns false, and leaves the state unchanged, if the innovation
  /// covariance is not positive definite or the result is not finite.
  bool update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R);

  Eigen::Vector3d position() const { return x_.head<3>(); }
  Eigen::Vector3d velocity() const { return x_.segment<3>(3); }
  Eigen::Vector3d disturbance() const { return x_.tail<3>(); }
  Eigen::Matrix3d positionCovariance() const { return P_.topLeftCorner<3, 3>(); }
  Eigen::Matrix3d velocityCovariance() const { return P_.block<3, 3>(3, 3); }
  Eigen::Matrix3d disturbanceCovariance() const { return P_.bottomRightCorner<3, 3>(); }
  const Vector9d& state() const { return x_; }
  const Matrix9d& covariance() const { return P_; }

 private:
  double sigma_d_;
  double initial_speed_sigma_;
  double initial_disturbance_sigma_;
  bool initialised_ = false;
  std::int64_t utime_ = 0;
  Vector9d x_ = Vector9d::Zero();
  Matrix9d P_ = Matrix9d::Zero();
};

}  // namespace lcdr::estimation
