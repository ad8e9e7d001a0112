// Message builders shared by the tests: valid messages as the stack's own publishers send them,
// for a test to send as they are or to spoil one field of. seq is left at 0 (set it, or let
// lcmio::Node::publish number them).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/model/robot_model.h"
#include "lcdr/pose_estimate_t.hpp"

namespace lcdr::testing {

/// The simulator's CABLE_STATE of the platform at p_OM moving at v_OM: the winch lengths and
/// speeds of `model` (ideal cables), tension_n on every winch, no faults.
cable_state_t cableStateAt(const model::RobotModel& model, std::int64_t utime, const Eigen::Vector3d& p_OM,
                           const Eigen::Vector3d& v_OM = Eigen::Vector3d::Zero(),
                           std::int8_t actuator_mode = cable_state_t::ACT_TRACK, double tension_n = 40.0);

/// The estimator's POSE_ESTIMATE of sample `sensor_utime` (utime = sensor_utime): 6 winches,
/// zero residuals, no winch excluded.
pose_estimate_t poseEstimateAt(std::int64_t sensor_utime, const Eigen::Vector3d& p_OM,
                               std::int8_t health = pose_estimate_t::HEALTH_OK,
                               const Eigen::Vector3d& v_OM = Eigen::Vector3d::Zero());

/// A HEARTBEAT as lcmio::Node sends it (contract::validateHeartbeat accepts it): the host, an
/// instance id "boot-<host>:<pid>:1700000000", no counters.
heartbeat_t heartbeatOf(const std::string& name, std::int32_t pid, std::int8_t state = heartbeat_t::STATE_RUNNING,
                        const std::string& host = "test-host");

}  // namespace lcdr::testing
