// Kalman filter on the platform position: constant velocity, white acceleration.
//
// State x = [p_OM ; v_OM] (6), in {O}. Between two samples dt apart the platform moves
// with constant velocity, perturbed by an acceleration that is white and piecewise
// constant over each interval, of standard deviation sigma_a per axis (the "discrete
// white noise acceleration" model, Bar-Shalom, Li, Kirubarajan 2001, §6.3.3):
//
//   x_k+1 = F x_k + G a_k,    F = [I  dt I ; 0  I] (6 x 6),   G = [dt^2/2 I ; dt I] (6 x 3)
//   Q     = sigma_a^2 G G^T = sigma_a^2 [dt^4/4 I   dt^3/2 I ; dt^3/2 I   dt^2 I]
//
// The measurement is a position fix z = p_OM + noise with the 3 x 3 covariance R of the
// least-squares fit (H = [I 0]). The update uses the Joseph form, which keeps P symmetric
// positive definite in floating point. The three axes are coupled only through R.
//
// Fixed-size Eigen throughout: nothing allocates.
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace lcdr::estimation {

class PositionFilter {
 public:
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;

  /// sigma_a: std dev of the white acceleration per axis [m/s^2], > 0.
  /// initial_speed_sigma: std dev of the velocity at initialisation [m/s], > 0.
  /// Throws std::invalid_argument otherwise.
  PositionFilter(double accel_noise_mps2, double initial_speed_sigma_mps);

  /// Changes sigma_a for the predictions from now on (> 0 and finite; otherwise ignored).
  void setAccelNoise(double accel_noise_mps2) {
    if (accel_noise_mps2 > 0.0 && accel_noise_mps2 < 1e300) sigma_a_ = accel_noise_mps2;
  }
  double accelNoise() const { return sigma_a_; }

  /// Forgets everything; the next fix initialises the filter.
  void reset();
  bool initialised() const { return initialised_; }
  /// utime of the state [us].
  std::int64_t utime() const { return utime_; }

  /// Starts at the fix z (covariance R) with zero velocity of std dev initial_speed_sigma.
  void initialise(std::int64_t utime, const Eigen::Vector3d& z, const Eigen::Matrix3d& R);

  /// Propagates the state to `utime` (x = F x, P = F P F^T + Q). A utime at or before the
  /// state's leaves the state unchanged. Requires initialised().
  void predict(std::int64_t utime);

  /// Fuses a position fix z with covariance R (symmetric positive definite) at the
  /// state's time. Returns false, and leaves the state unchanged, if the innovation
  /// covariance is not positive definite or the result is not finite.
  bool update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R);

  Eigen::Vector3d position() const { return x_.head<3>(); }
  Eigen::Vector3d velocity() const { return x_.tail<3>(); }
  Eigen::Matrix3d positionCovariance() const { return P_.topLeftCorner<3, 3>(); }
  Eigen::Matrix3d velocityCovariance() const { return P_.bottomRightCorner<3, 3>(); }
  const Vector6d& state() const { return x_; }
  const Matrix6d& covariance() const { return P_; }

 private:
  double sigma_a_;
  double initial_speed_sigma_;
  bool initialised_ = false;
  std::int64_t utime_ = 0;
  Vector6d x_ = Vector6d::Zero();
  Matrix6d P_ = Matrix6d::Zero();
};

}  // namespace lcdr::estimation
