// lcdr-mission's logic: the command line, the MISSION_REQUEST it builds, and the wait for the
// planner's answer. src/main.cpp only calls run(); the tests call the pieces.
//
//   lcdr-mission [--lcm-url URL] [--request-id N] [--timeout S] [--wait-complete] KIND [options]
//     circle     [--center X,Y,Z] [--radius R] [--duration T] [--max-speed V]
//                (left out: the planner's defaults, the paper's circle: centre (-0.1, 0, -0.4) m,
//                radius 0.1 m, 5 s)
//     move-to    --target X,Y,Z [--max-speed V]
//     waypoints  --points "X,Y,Z;X,Y,Z;..." [--max-speed V]
//     stop
//     mode       hold|track|disable
//                (CONTROL_MODE to the controller, checked by the DDS bridge's own check,
//                dds_bridge::validateMode; it waits for CONTROLLER_STATUS to show the mode:
//                0 the controller is in it, 1 it stays in another (the reason is printed),
//                2 no CONTROLLER_STATUS within --timeout. HOLD latches in the controller: after an
//                estimator restart `lcdr-mission mode track` resumes tracking.)
//
// It sends one MISSION_REQUEST and waits for the PLANNER_STATUS with its request_id, prints it
// ("ACCEPTED request 17: ..." or "REJECTED request 17: <reason>") and exits with
//   0  accepted (with --wait-complete: and its trajectory completed),
//   1  rejected (with --wait-complete: or its trajectory was replaced before completing, e.g. by
//      a STOP),
//   2  bad arguments, or no answer within --timeout.
// --timeout S (default 5 s) bounds the wait for the answer; with --wait-complete it also bounds
// each silence after it: the planner reports an ACTIVE trajectory at 10 Hz, so the tool gives up
// only when the planner has said nothing about the trajectory for S seconds, however long the
// mission is. An accepted request that needs no motion (e.g. STOP with nothing running) is
// complete at once.
// --request-id defaults to defaultRequestId() (time and pid).
//
// Numbers follow lcdr::cli's rules (lcdr/cli/args.h): NaN and infinities are refused here already.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/lcmio/node.h"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/planning/mission.h"

namespace lcdr::mission_cli {

inline constexpr int kExitAccepted = 0;
inline constexpr int kExitRejected = 1;
inline constexpr int kExitUsage = 2;   ///< bad arguments or timeout

/// Default of --timeout [s].
inline constexpr double kDefaultTimeout_s = 5.0;

struct Options {
  planning::MissionRequest request;   ///< request_id 0 until run() fills in the default
  int mode = -1;                      ///< `mode`: control_mode_t::MODE_*; -1 = a mission
  std::string lcm_url;                ///< "" = $LCM_DEFAULT_URL or the project default
  double timeout_s = kDefaultTimeout_s;
  bool wait_complete = false;
};

/// Parses the command line (args[0] = program name). Returns true if a mission is to be sent;
/// otherwise *exit_code is 0 (--help printed on `out`) or kExitUsage (the error on `err`).
bool parseCommandLine(const std::vector<std::string>& args, Options& options, int* exit_code,
                      std::ostream& out, std::ostream& err);

/// "X,Y,Z;X,Y,Z;..." (blanks around values allowed, an optional trailing ';') -> points [m].
/// Throws cli::ArgumentError naming `option` and the point's number.
std::vector<Eigen::Vector3d> parseWaypoints(const std::string& text, const std::string& option);

/// A request id > 0 from the wall-clock time in ms and the pid: unique across calls more than
/// a millisecond apart, and across processes started in the same millisecond.
std::int64_t defaultRequestId();

/// What a wait ended with.
struct Outcome {
  int exit_code = kExitUsage;
  std::string message;   ///< the line to print, e.g. "REJECTED request 17: <reason>"
};

/// The wait as a state machine over PLANNER_STATUS messages (no LCM, for tests).
class StatusWaiter {
 public:
  StatusWaiter(std::int64_t request_id, bool wait_complete);

  /// Feeds one status. Returns true if it concerned this request or its trajectory (the
  /// liveness timeout restarts).
  bool onStatus(const planner_status_t& status);
  /// The wait is over; outcome() is final.
  bool done() const { return done_; }
  const Outcome& outcome() const { return outcome_; }
  /// Answered (accepted) and now waiting for COMPLETED.
  bool accepted() const { return accepted_; }
  std::int64_t trajectoryId() const { return trajectory_id_; }
  /// The outcome when the wait times out.
  Outcome timedOut(double timeout_s, const std::string& url) const;

 private:
  std::int64_t request_id_;
  bool wait_complete_;
  bool accepted_ = false;
  std::int64_t trajectory_id_ = 0;
  bool done_ = false;
  Outcome outcome_;
};

/// Publishes the request on `node` (utime = wall clock) and waits as described above; prints
/// the accepted line on `out` as soon as it arrives when waiting for completion. Returns the
/// outcome (its message is not printed).
Outcome sendAndWait(lcmio::Node& node, const planning::MissionRequest& request, double timeout_s,
                    bool wait_complete, std::ostream& out);

/// How long the controller may show another mode after the request before the answer is "it
/// stays there" (a few control steps; the DDS bridge waits as long, kModeConfirm_us).
inline constexpr double kModeConfirm_s = 0.2;

/// The wait for a mode request over CONTROLLER_STATUS (no LCM, for tests): accepted when the
/// controller reports `mode`, rejected when it still reports another kModeConfirm_s after the
/// request was sent.
class ModeWaiter {
 public:
  ModeWaiter(std::int64_t request_id, int mode) : request_id_(request_id), mode_(mode) {}
  /// A CONTROLLER_STATUS (mode, mode_reason) received `since_sent_s` after the request.
  void onStatus(int mode, const std::string& reason, double since_sent_s);
  bool done() const { return done_; }
  const Outcome& outcome() const { return outcome_; }

 private:
  std::int64_t request_id_;
  int mode_;
  bool done_ = false;
  Outcome outcome_;
};

/// Publishes CONTROL_MODE `mode` (after dds_bridge::validateMode) and waits as ModeWaiter says.
Outcome sendModeAndWait(lcmio::Node& node, std::int64_t request_id, int mode, double timeout_s);

/// The whole tool: parse, send, wait, print (status lines on `out`, errors on `err`); returns
/// the exit code.
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace lcdr::mission_cli
