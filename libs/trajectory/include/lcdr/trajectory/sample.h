// One sample of a desired platform trajectory.
//
// Notation as in lcdr/model/robot_model.h: M is the platform centre, {O} the fixed frame
// (origin at the centre of the top plate, z up). Every trajectory in this library
// (CircleTrajectory, PointToPoint, PiecewisePolynomial) is sampled into this struct; the
// controller uses it as X_d, dX_d/dt, d2X_d/dt2 of Eq. 19 of the LCDR paper.
#pragma once

#include <Eigen/Core>

namespace lcdr::trajectory {

/// Desired position, velocity and acceleration of the platform centre M, all in {O}.
struct Sample {
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();   ///< position of M from O [m]
  Eigen::Vector3d v_OM = Eigen::Vector3d::Zero();   ///< velocity of M in {O} [m/s]
  Eigen::Vector3d a_OM = Eigen::Vector3d::Zero();   ///< acceleration of M in {O} [m/s^2]
};

}  // namespace lcdr::trajectory
