#include "lcdr/estimation/position_filter.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace lcdr::estimation {

PositionFilter::PositionFilter(double accel_noise_mps2, double initial_speed_sigma_mps)
    : sigma_a_(accel_noise_mps2), initial_speed_sigma_(initial_speed_sigma_mps) {
  if (!(std::isfinite(sigma_a_) && sigma_a_ > 0.0)) {
    throw std::invalid_argument("PositionFilter: accel noise must be finite and > 0, got " +
                                std::to_string(sigma_a_));
  }
  if (!(std::isfinite(initial_speed_sigma_) && initial_speed_sigma_ > 0.0)) {
    throw std::invalid_argument("PositionFilter: initial speed sigma must be finite and > 0, got " +
                                std::to_string(initial_speed_sigma_));
  }
}

void PositionFilter::reset() {
  initialised_ = false;
  utime_ = 0;
  x_.setZero();
  P_.setZero();
}

void PositionFilter::initialise(std::int64_t utime, const Eigen::Vector3d& z, const Eigen::Matrix3d& R) {
  utime_ = utime;
  x_.head<3>() = z;
  x_.tail<3>().setZero();
  P_.setZero();
  P_.topLeftCorner<3, 3>() = R;
  P_.bottomRightCorner<3, 3>() =
      Eigen::Matrix3d::Identity() * (initial_speed_sigma_ * initial_speed_sigma_);
  initialised_ = true;
}

void PositionFilter::predict(std::int64_t utime) {
  if (!initialised_ || utime <= utime_) return;
  const double dt = static_cast<double>(utime - utime_) * 1e-6;
  utime_ = utime;
  // x = F x with F = [I dt I ; 0 I].
  x_.head<3>() += dt * x_.tail<3>();
  // P = F P F^T, written out by blocks (P = [A B ; B^T C]):
  //   A' = A + dt (B + B^T) + dt^2 C,   B' = B + dt C,   C' = C.
  const Eigen::Matrix3d A = P_.topLeftCorner<3, 3>();
  const Eigen::Matrix3d B = P_.topRightCorner<3, 3>();
  const Eigen::Matrix3d C = P_.bottomRightCorner<3, 3>();
  const Eigen::Matrix3d B_new = B + dt * C;
  P_.topLeftCorner<3, 3>() = A + dt * (B + B.transpose()) + (dt * dt) * C;
  P_.topRightCorner<3, 3>() = B_new;
  P_.bottomLeftCorner<3, 3>() = B_new.transpose();
  // + Q, the discrete white noise acceleration (Bar-Shalom et al. 2001, §6.3.3).
  const double q = sigma_a_ * sigma_a_;
  const double dt2 = dt * dt;
  P_.topLeftCorner<3, 3>().diagonal().array() += q * dt2 * dt2 / 4.0;
  P_.topRightCorner<3, 3>().diagonal().array() += q * dt2 * dt / 2.0;
  P_.bottomLeftCorner<3, 3>().diagonal().array() += q * dt2 * dt / 2.0;
  P_.bottomRightCorner<3, 3>().diagonal().array() += q * dt2;
}

bool PositionFilter::update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R) {
  if (!initialised_) return false;
  // H = [I 0]: innovation y = z - p, S = P_pp + R, K = P H^T S^-1 = P.leftCols(3) S^-1.
  const Eigen::Vector3d y = z - x_.head<3>();
  const Eigen::Matrix3d S = P_.topLeftCorner<3, 3>() + R;
  const Eigen::LLT<Eigen::Matrix3d> llt(S);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 6, 3> PHt = P_.leftCols<3>();
  const Eigen::Matrix<double, 6, 3> K = llt.solve(PHt.transpose()).transpose();
  const Vector6d x_new = x_ + K * y;
  // Joseph form: P = (I - K H) P (I - K H)^T + K R K^T.
  Matrix6d IKH = Matrix6d::Identity();
  IKH.leftCols<3>() -= K;
  Matrix6d P_new = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  P_new = 0.5 * (P_new + P_new.transpose()).eval();
  if (!x_new.allFinite() || !P_new.allFinite()) return false;
  x_ = x_new;
  P_ = P_new;
  return true;
}

}  // namespace lcdr::estimation
