// The estimator process's logic (services/estimator/main.cpp only parses arguments):
// CABLE_STATE in, POSE_ESTIMATE out, one estimate per valid sample (docs/architecture.md).
//
//   - Every CABLE_STATE is checked by lcdr::contract (checkCableState, and its utime by a
//     SampleClock): a malformed one, or one out of line with the sensor clock, is counted
//     ("rejected_msgs"), reported (setError) and answered with nothing. A bad reading of one
//     winch (FAULT_ENCODER, or an implausible length, speed or tension) excludes that winch
//     (the Estimator reports DEGRADED; counted as "bad_readings"). A repeated sample (the
//     simulator re-sends an unanswered one in lockstep) gets the same estimate again.
//   - POSE_ESTIMATE: sensor_utime = utime = the CABLE_STATE's utime (the sensor clock, so
//     lockstep runs are deterministic); solve_time_us is the wall-clock time of the update.
//   - Counters in HEARTBEAT: estimates, rejected_msgs, degraded, lost (estimates of that
//     health), plus the Node's own (rx_/tx_ per channel, decode_errors).
//   - Heartbeat state: STARTING until the first estimate, then RUNNING (OK), DEGRADED
//     (one winch excluded) or FAULT (LOST: no valid estimate). The heartbeat's utime is
//     the wall clock, as in every process (lcmio::NodeLoop).
//   - Event-driven: run() is lcmio::NodeLoop::spin; nothing happens between messages
//     except the heartbeat at rates.heartbeat_rate_hz.
#pragma once

#include <cstdint>
#include <string>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/contract/messages.h"
#include "lcdr/estimation/estimator.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/pose_estimate_t.hpp"

namespace lcdr::estimation {

class EstimatorNode {
 public:
  /// Subscribes to CABLE_STATE on `node`. Throws std::invalid_argument for an unusable
  /// config (see Estimator).
  EstimatorNode(const config::LcdrConfig& config, lcmio::Node& node);

  /// Handles messages until a stop is requested (lcmio::requestStop or a signal).
  void run();

  /// Handles one CABLE_STATE as if it had arrived (run() calls it for each message).
  void onCableState(const cable_state_t& msg);

  /// Fills a POSE_ESTIMATE from an estimate (seq is set by Node::publish).
  static void toMessage(const Estimate& estimate, pose_estimate_t& msg);

  const Estimator& estimator() const { return estimator_; }

 private:
  config::LcdrConfig config_;
  lcmio::Node& node_;
  Estimator estimator_;
  pose_estimate_t msg_;             // reused: its residual array keeps its capacity
  std::int64_t& estimates_;
  std::int64_t& rejected_;
  std::int64_t& degraded_;
  std::int64_t& lost_;
  std::int64_t& bad_readings_;
  contract::Bounds bounds_;
  contract::SampleClock clock_;
};

}  // namespace lcdr::estimation
