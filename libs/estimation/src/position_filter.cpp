#include "lcdr/estimation/position_filter.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace lcdr::estimation {

namespace {

void requirePositive(double value, const char* what) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string("PositionFilter: ") + what + " must be finite and > 0, got " +
                                std::to_string(value));
  }
}

}  // namespace

PositionFilter::PositionFilter(double disturbance_walk, double initial_speed_sigma_mps,
                               double initial_disturbance_sigma_mps2)
    : sigma_d_(disturbance_walk),
      initial_speed_sigma_(initial_speed_sigma_mps),
      initial_disturbance_sigma_(initial_disturbance_sigma_mps2) {
  requirePositive(sigma_d_, "disturbance walk");
  requirePositive(initial_speed_sigma_, "initial speed sigma");
  requirePositive(initial_disturbance_sigma_, "initial disturbance sigma");
}

void PositionFilter::reset() {
  initialised_ = false;
  utime_ = 0;
  x_.setZero();
  P_.setZero();
}

void PositionFilter::initialise(std::int64_t utime, const Eigen::Vector3d& z, const Eigen::Matrix3d& R) {
  utime_ = utime;
  x_.setZero();
  x_.head<3>() = z;
  P_.setZero();
  P_.topLeftCorner<3, 3>() = R;
  P_.block<3, 3>(3, 3).diagonal().setConstant(initial_speed_sigma_ * initial_speed_sigma_);
  P_.bottomRightCorner<3, 3>().diagonal().setConstant(initial_disturbance_sigma_ * initial_disturbance_sigma_);
  initialised_ = true;
}

void PositionFilter::predict(std::int64_t utime) {
  predict(utime, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero());
}

void PositionFilter::predict(std::int64_t utime, const Eigen::Vector3d& accel_mps2, const Eigen::Matrix3d& accel_cov) {
  if (!initialised_ || utime <= utime_) return;
  const double dt = static_cast<double>(utime - utime_) * 1e-6;
  const double dt2 = dt * dt;
  utime_ = utime;
  // x = F x + G a.
  const Eigen::Vector3d v = x_.segment<3>(3);
  const Eigen::Vector3d a = accel_mps2 + x_.tail<3>();
  x_.head<3>() += dt * v + (0.5 * dt2) * a;
  x_.segment<3>(3) += dt * a;
  // P = F P F^T + Q. F has identity blocks on its diagonal, so this is a few 3x3 products;
  // the general form is cheap enough at 9 x 9 and leaves nothing to get wrong.
  Matrix9d F = Matrix9d::Identity();
  F.block<3, 3>(0, 3).diagonal().setConstant(dt);
  F.block<3, 3>(0, 6).diagonal().setConstant(0.5 * dt2);
  F.block<3, 3>(3, 6).diagonal().setConstant(dt);
  Matrix9d P = F * P_ * F.transpose();
  // The input's noise, through G = [dt^2/2 I ; dt I ; 0].
  P.topLeftCorner<3, 3>() += (0.25 * dt2 * dt2) * accel_cov;
  P.block<3, 3>(0, 3) += (0.5 * dt2 * dt) * accel_cov;
  P.block<3, 3>(3, 0) += (0.5 * dt2 * dt) * accel_cov;
  P.block<3, 3>(3, 3) += dt2 * accel_cov;
  // d's random walk, integrated over the interval (the Wiener process acceleration model).
  const double q = sigma_d_ * sigma_d_;
  const double blocks[3][3] = {{dt2 * dt2 * dt / 20.0, dt2 * dt2 / 8.0, dt2 * dt / 6.0},
                               {dt2 * dt2 / 8.0, dt2 * dt / 3.0, dt2 / 2.0},
                               {dt2 * dt / 6.0, dt2 / 2.0, dt}};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) P.block<3, 3>(3 * i, 3 * j).diagonal().array() += q * blocks[i][j];
  }
  P_ = 0.5 * (P + P.transpose());
}

bool PositionFilter::update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R) {
  if (!initialised_) return false;
  // H = [I 0 0]: innovation y = z - p, S = P_pp + R, K = P H^T S^-1 = P.leftCols(3) S^-1.
  const Eigen::Vector3d y = z - x_.head<3>();
  const Eigen::Matrix3d S = P_.topLeftCorner<3, 3>() + R;
  const Eigen::LLT<Eigen::Matrix3d> llt(S);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 9, 3> PHt = P_.leftCols<3>();
  const Eigen::Matrix<double, 9, 3> K = llt.solve(PHt.transpose()).transpose();
  const Vector9d x_new = x_ + K * y;
  // Joseph form: P = (I - K H) P (I - K H)^T + K R K^T.
  Matrix9d IKH = Matrix9d::Identity();
  IKH.leftCols<3>() -= K;
  Matrix9d P_new = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  P_new = 0.5 * (P_new + P_new.transpose()).eval();
  if (!x_new.allFinite() || !P_new.allFinite()) return false;
  x_ = x_new;
  P_ = P_new;
  return true;
}

}  // namespace lcdr::estimation
