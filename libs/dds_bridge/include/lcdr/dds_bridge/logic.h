// The DDS bridge's logic that needs neither DDS nor LCM: the samples it publishes to external
// supervisors, the commands it receives from them (as plain C++), the checks every command
// passes before anything is forwarded, the command rate limit and the output decimation.
//
// Positions are of the platform centre M, measured from O and expressed in {O} (origin at the
// centre of the top plate, z up; docs/model.md §2) [m]. The enumeration values are those of the
// LCM contract (lcmtypes/*.lcm) and of services/dds_bridge/idl/lcdr_dds.idl.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/planning/mission.h"

namespace lcdr::dds_bridge {

/// An octet field whose input is stale or was never seen (mode, solve status, health, planner status).
inline constexpr std::uint8_t kUnknown = 255;
/// ProcessHealth.heartbeat_state of a process silent for dds.heartbeat_timeout_ms.
inline constexpr std::uint8_t kSilent = 5;
/// Ack.command
inline constexpr std::uint8_t kCommandMission = 1;
inline constexpr std::uint8_t kCommandMode = 2;
/// Ack.result
inline constexpr std::uint8_t kAccepted = 1;
inline constexpr std::uint8_t kRejected = 2;
/// Longest free-text field accepted in a command (requester) [characters].
inline constexpr std::size_t kMaxTextLength = 256;

/// lcdr/state. Values of a stale input are NaN (octets kUnknown) with its *_fresh flag false.
struct StateSample {
  std::int64_t utime = 0;   ///< [us] bridge wall clock
  std::uint64_t seq = 0;
  bool controller_fresh = false;
  std::uint8_t mode = kUnknown;
  std::string mode_reason;
  std::int64_t trajectory_id = 0;
  Eigen::Vector3d desired_position = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d tracking_error = Eigen::Vector3d::Constant(NAN);
  double min_tension = NAN;
  double max_tension = NAN;
  std::uint8_t solve_status = kUnknown;
  bool estimate_fresh = false;
  std::uint8_t estimator_health = kUnknown;
  Eigen::Vector3d estimated_position = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d estimated_velocity = Eigen::Vector3d::Constant(NAN);
  std::int64_t sensor_utime = 0;
  std::int64_t planner_request_id = 0;
  std::uint8_t planner_status = kUnknown;
  double planner_progress = 0.0;
};

struct ProcessHealthSample {
  std::string name;
  std::int32_t pid = 0;
  std::uint8_t heartbeat_state = kSilent;   ///< heartbeat_t::STATE_* or kSilent
  double age_s = 0.0;
  std::string last_error;
};

/// lcdr/health
struct HealthSample {
  std::int64_t utime = 0;
  std::uint64_t seq = 0;
  std::vector<ProcessHealthSample> processes;
};

/// lcdr/ack
struct AckSample {
  std::int64_t utime = 0;
  std::int64_t request_id = 0;
  std::uint8_t command = kCommandMission;
  std::uint8_t result = kRejected;
  std::string reason;
};

/// lcdr/mission as received. `kind` is the raw octet (unknown values are kept to be reported);
/// request.kind is set from it when known.
struct MissionCommand {
  int kind = 0;
  planning::MissionRequest request;
  std::string requester;
};

/// lcdr/mode as received.
struct ModeCommand {
  std::int64_t request_id = 0;
  int mode = -1;   ///< 0 DISABLED, 1 HOLD, 2 TRACK (control_mode_t::MODE_*)
  std::string requester;
};

/// The bridge's own checks of a mission, before it is forwarded to the planner: request id
/// present (> 0), known kind, finite numbers (planning::validateParameters), every position the
/// mission names inside limits.workspace_min_m..max_m (a circle: its whole extent, with the
/// planner's defaults for parameters left at 0), max_speed <= limits.max_speed_mps, a circle's
/// speed 2 pi r / T <= limits.max_speed_mps and T <= planner.max_duration_s, 1..planner.max_waypoints
/// waypoints, a requester of at most kMaxTextLength characters. Returns "" if it may be forwarded,
/// else the reason for lcdr/ack. The planner checks again (tension feasibility along the path).
std::string validateMission(const MissionCommand& command, const config::LcdrConfig& config);

/// Checks of a mode request: request id > 0, mode 0..2, requester length. "" = may be forwarded.
/// The one check of a mode request, for the DDS bridge and lcdr-mission mode alike.
std::string validateMode(const ModeCommand& command);

/// "DISABLED", "HOLD", "TRACK", or "unknown".
const char* modeName(int mode);
/// A mode as an operator types it: hold, track, disable or disabled, in any case -> 0..2
/// (control_mode_t::MODE_*); -1 for anything else.
int parseModeName(const std::string& text);

/// A token bucket: `rate_per_s` tokens per second, at most `burst` stored, one per command.
class TokenBucket {
 public:
  TokenBucket(double rate_per_s, int burst);
  /// Takes a token at monotonic time now_us; false = rate-limited.
  bool take(std::int64_t now_us);

 private:
  double rate_per_us_;
  double burst_;
  double tokens_;
  std::int64_t last_us_ = -1;
};

/// Fixed-rate schedule on a monotonic clock: due(now) is true once per period. After a stall of
/// more than one period it restarts from now instead of bursting to catch up.
class Decimator {
 public:
  explicit Decimator(double rate_hz);
  bool due(std::int64_t now_us);
  std::int64_t period_us() const { return period_us_; }
  /// Microseconds until the next due time (0 if due now).
  std::int64_t untilDue(std::int64_t now_us) const;

 private:
  std::int64_t period_us_;
  std::int64_t next_us_ = -1;
};

}  // namespace lcdr::dds_bridge
