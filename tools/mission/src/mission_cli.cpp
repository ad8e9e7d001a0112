#include "lcdr/mission_cli/mission_cli.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/dds_bridge/logic.h"
#include "lcdr/cli/args.h"
#include "lcdr/cli/service.h"
#include "lcdr/planning/messages.h"

namespace lcdr::mission_cli {

namespace {

constexpr const char* kFooter = R"(
Exit codes: 0 accepted (with --wait-complete: and completed; mode: the controller is in it),
1 rejected (or, with --wait-complete, replaced before completing; mode: the controller stays in
another mode), 2 bad arguments or no answer in time.
Positions X,Y,Z are of the platform centre in {O} (origin at the top plate centre, z up) [m],
e.g. --target -0.1,0,-0.4 or --target "-0.1, 0, -0.4". NaN and infinities are refused.)";

double positive(const std::string& text, const std::string& option) {
  const double v = cli::parseNumber(text, option);
  if (!(v > 0.0)) {
    std::ostringstream msg;
    msg << option << " must be > 0, got " << v;
    throw cli::ArgumentError(msg.str());
  }
  return v;
}

}  // namespace

std::vector<Eigen::Vector3d> parseWaypoints(const std::string& text, const std::string& option) {
  std::vector<Eigen::Vector3d> points;
  std::size_t begin = 0;
  int index = 0;
  while (begin <= text.size()) {
    std::size_t end = text.find(';', begin);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(begin, end - begin);
    const bool last = end == text.size();
    const bool blank = item.find_first_not_of(" \t") == std::string::npos;
    if (!(last && blank && index > 0)) {   // a trailing ';' is allowed
      ++index;
      points.push_back(cli::parseVector3(item, option + " (point " + std::to_string(index) + ")"));
    }
    begin = end + 1;
  }
  return points;
}

std::int64_t defaultRequestId() {
  const std::int64_t ms = lcmio::wallUtime() / 1000;
  return ms * 100000 + static_cast<std::int64_t>(::getpid()) % 100000;
}

bool parseCommandLine(const std::vector<std::string>& args, Options& options, int* exit_code,
                      std::ostream& out, std::ostream& err) {
  CLI::App app{"lcdr-mission: sends one mission to lcdr-planner (MISSION_REQUEST) and waits for its answer "
               "(PLANNER_STATUS)",
               "lcdr-mission"};
  app.footer(kFooter);
  app.require_subcommand(1);
  app.fallthrough();   // the common options may follow the subcommand
  std::int64_t request_id = 0;
  std::string timeout = "5";
  static_assert(kDefaultTimeout_s == 5.0, "the --timeout default string");
  app.add_option("--request-id", request_id, "request id > 0 (default: from the time and the pid)")->type_name("N");
  app.add_option("--lcm-url", options.lcm_url, "LCM URL (default: $LCM_DEFAULT_URL, else loopback ttl=0)")
      ->type_name("URL");
  app.add_option("--timeout", timeout, "seconds to wait for the answer (and, with --wait-complete, for each "
                                       "progress report)")
      ->type_name("S")
      ->capture_default_str();
  app.add_flag("--wait-complete", options.wait_complete, "also wait until the trajectory has completed");

  std::string centre, radius, duration, target, points, max_speed;
  CLI::App* circle = app.add_subcommand("circle", "one turn of a horizontal circle (Eq. 23-26), from rest to rest");
  circle->add_option("--center", centre, "centre X,Y,Z [m] (default: the paper's (-0.1, 0, -0.4))")->type_name("X,Y,Z");
  circle->add_option("--radius", radius, "radius [m] (default 0.1)")->type_name("R");
  circle->add_option("--duration", duration, "time for the turn [s] (default 5)")->type_name("T");
  CLI::App* move = app.add_subcommand("move-to", "a rest-to-rest move to a point");
  move->add_option("--target", target, "goal X,Y,Z [m]")->type_name("X,Y,Z")->required();
  CLI::App* way = app.add_subcommand("waypoints", "rest-to-rest moves through points in order");
  way->add_option("--points", points, "\"X,Y,Z;X,Y,Z;...\" [m]")->type_name("LIST")->required();
  for (CLI::App* sub : {circle, move, way}) {
    sub->add_option("--max-speed", max_speed, "speed limit [m/s] (default: the configured limit)")->type_name("V");
  }
  CLI::App* stop = app.add_subcommand("stop", "a smooth stop of the running trajectory");
  std::string mode_name;
  CLI::App* mode = app.add_subcommand("mode", "the controller's mode (CONTROL_MODE): hold, track or disable");
  mode->add_option("mode", mode_name, "hold | track | disable")->required();

  if (!cli::parseArgs(app, args, "lcdr-mission", exit_code, out, err)) return false;

  try {
    planning::MissionRequest& r = options.request;
    r = planning::MissionRequest{};
    if (request_id < 0 || (request_id == 0 && app.count("--request-id") > 0)) {
      throw cli::ArgumentError("--request-id must be > 0, got " + std::to_string(request_id));
    }
    r.request_id = request_id;
    options.timeout_s = positive(timeout, "--timeout");
    if (!max_speed.empty()) r.max_speed_mps = positive(max_speed, "--max-speed");
    if (circle->parsed()) {
      r.kind = planning::MissionKind::kCircle;
      if (!centre.empty()) r.center_O = cli::parseVector3(centre, "--center");
      if (!radius.empty()) r.radius_m = positive(radius, "--radius");
      if (!duration.empty()) r.duration_s = positive(duration, "--duration");
    } else if (move->parsed()) {
      r.kind = planning::MissionKind::kMoveTo;
      r.target_O = cli::parseVector3(target, "--target");
    } else if (way->parsed()) {
      r.kind = planning::MissionKind::kWaypoints;
      r.waypoints_O = parseWaypoints(points, "--points");
      if (r.waypoints_O.size() > 32767) throw cli::ArgumentError("--points: more than 32767 points");
    } else if (stop->parsed()) {
      r.kind = planning::MissionKind::kStop;
    } else if (mode->parsed()) {
      options.mode = dds_bridge::parseModeName(mode_name);
      if (options.mode < 0) throw cli::ArgumentError("mode: expected hold, track or disable, got '" + mode_name + "'");
    }
  } catch (const cli::ArgumentError& e) {
    err << "lcdr-mission: " << e.what() << "\n";
    *exit_code = kExitUsage;
    return false;
  }
  return true;
}

// ---- StatusWaiter ----------------------------------------------------------------------------

StatusWaiter::StatusWaiter(std::int64_t request_id, bool wait_complete)
    : request_id_(request_id), wait_complete_(wait_complete) {}

bool StatusWaiter::onStatus(const planner_status_t& s) {
  if (done_) return false;
  const std::string tag = " request " + std::to_string(request_id_);
  if (!accepted_) {
    if (s.request_id != request_id_) return false;
    if (s.status == planner_status_t::STATUS_REJECTED) {
      done_ = true;
      outcome_ = {kExitRejected, "REJECTED" + tag + ": " + s.reason};
      return true;
    }
    if (s.status != planner_status_t::STATUS_ACCEPTED) return false;   // not the answer
    accepted_ = true;
    trajectory_id_ = s.active_trajectory_id;
    outcome_ = {kExitAccepted, "ACCEPTED" + tag + ": " + s.reason};
    // No trajectory of its own (e.g. STOP with nothing running): nothing to wait for.
    if (!wait_complete_ || s.active_trajectory_id == 0) done_ = true;
    return true;
  }
  // Accepted: wait for the COMPLETED of our trajectory. Trajectory ids only increase, so a
  // status about a later trajectory means ours was replaced.
  if (s.active_trajectory_id == trajectory_id_) {
    if (s.status == planner_status_t::STATUS_COMPLETED) {
      done_ = true;
      outcome_ = {kExitAccepted, "COMPLETED" + tag + ": trajectory " + std::to_string(trajectory_id_)};
    }
    return true;
  }
  if (s.active_trajectory_id > trajectory_id_ &&
      (s.status == planner_status_t::STATUS_ACCEPTED || s.status == planner_status_t::STATUS_ACTIVE ||
       s.status == planner_status_t::STATUS_COMPLETED)) {
    done_ = true;
    outcome_ = {kExitRejected, "REPLACED" + tag + ": trajectory " + std::to_string(trajectory_id_) +
                                   " was replaced by trajectory " + std::to_string(s.active_trajectory_id) +
                                   " (request " + std::to_string(s.request_id) + ") before it completed"};
    return true;
  }
  return false;
}

Outcome StatusWaiter::timedOut(double timeout_s, const std::string& url) const {
  std::ostringstream msg;
  msg << "lcdr-mission: ";
  if (!accepted_) {
    msg << "no answer to request " << request_id_ << " within " << timeout_s
        << " s (is lcdr-planner running on " << url << "?)";
  } else {
    msg << "request " << request_id_ << " was accepted, but nothing was heard about trajectory " << trajectory_id_
        << " for " << timeout_s << " s";
  }
  return {kExitUsage, msg.str()};
}

// ---- sending ---------------------------------------------------------------------------------

Outcome sendAndWait(lcmio::Node& node, const planning::MissionRequest& request, double timeout_s,
                    bool wait_complete, std::ostream& out) {
  StatusWaiter waiter(request.request_id, wait_complete);
  bool heard = false;   // a status about our request or trajectory arrived
  node.subscribe<planner_status_t>(channels::PLANNER_STATUS, [&](const planner_status_t& s) {
    const bool was_accepted = waiter.accepted();
    if (waiter.onStatus(s)) heard = true;
    if (!was_accepted && waiter.accepted() && !waiter.done()) out << waiter.outcome().message << "\n" << std::flush;
  });
  mission_request_t msg = planning::toMessage(request);
  msg.utime = lcmio::wallUtime();
  node.publish(channels::MISSION_REQUEST, msg);

  const std::int64_t timeout_us = static_cast<std::int64_t>(timeout_s * 1e6);
  std::int64_t last_heard_us = lcmio::monotonicUtime();
  while (!waiter.done()) {
    const std::int64_t silence_us = lcmio::monotonicUtime() - last_heard_us;
    if (silence_us >= timeout_us) return waiter.timedOut(timeout_s, node.url());
    if (lcmio::stopRequested()) return {kExitUsage, "lcdr-mission: interrupted"};
    node.handleFor(std::min<std::int64_t>(timeout_us - silence_us, 100000));
    if (heard) {   // the liveness clock restarts (the answer, then every ACTIVE report)
      heard = false;
      last_heard_us = lcmio::monotonicUtime();
    }
  }
  return waiter.outcome();
}

void ModeWaiter::onStatus(int mode, const std::string& reason, double since_sent_s) {
  if (done_) return;
  const std::string tag = " mode request " + std::to_string(request_id_);
  if (mode == mode_) {
    done_ = true;
    outcome_ = {kExitAccepted, "ACCEPTED" + tag + ": controller in " + dds_bridge::modeName(mode) +
                                   (reason.empty() ? "" : ": " + reason)};
  } else if (since_sent_s > kModeConfirm_s) {
    done_ = true;
    outcome_ = {kExitRejected, "REJECTED" + tag + ": controller stays in " + std::string(dds_bridge::modeName(mode)) +
                                   ": " + reason};
  }
}

Outcome sendModeAndWait(lcmio::Node& node, std::int64_t request_id, int mode, double timeout_s) {
  dds_bridge::ModeCommand command{request_id, mode, "lcdr-mission pid " + std::to_string(::getpid())};
  if (const std::string problem = dds_bridge::validateMode(command); !problem.empty())
    return {kExitUsage, "lcdr-mission: mode request refused: " + problem};
  ModeWaiter waiter(request_id, mode);
  std::int64_t sent_us = 0;
  node.subscribe<controller_status_t>(channels::CONTROLLER_STATUS, [&](const controller_status_t& s) {
    if (sent_us > 0) waiter.onStatus(s.mode, s.mode_reason, (lcmio::monotonicUtime() - sent_us) * 1e-6);
  });
  control_mode_t msg{};
  msg.utime = lcmio::wallUtime();
  msg.mode = static_cast<std::int8_t>(command.mode);
  msg.reason = "mission-cli: " + command.requester + " (request " + std::to_string(request_id) + ")";
  node.publish(channels::CONTROL_MODE, msg);
  sent_us = lcmio::monotonicUtime();
  const std::int64_t timeout_us = static_cast<std::int64_t>(timeout_s * 1e6);
  while (!waiter.done()) {
    if (lcmio::monotonicUtime() - sent_us >= timeout_us)
    {
      std::ostringstream why;
      why << "lcdr-mission: no CONTROLLER_STATUS within " << timeout_s << " s (is lcdr-controller running on "
          << node.url() << "?)";
      return {kExitUsage, why.str()};
    }
    if (lcmio::stopRequested()) return {kExitUsage, "lcdr-mission: interrupted"};
    node.handleFor(50000);
  }
  return waiter.outcome();
}

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  Options options;
  int exit_code = kExitUsage;
  if (!parseCommandLine(args, options, &exit_code, out, err)) return exit_code;
  if (options.request.request_id == 0) options.request.request_id = defaultRequestId();
  try {
    lcmio::installStopSignals();
    lcmio::Node node("mission-cli", lcmio::lcmUrl(options.lcm_url));
    const Outcome outcome =
        options.mode >= 0 ? sendModeAndWait(node, options.request.request_id, options.mode, options.timeout_s)
                          : sendAndWait(node, options.request, options.timeout_s, options.wait_complete, out);
    (outcome.exit_code == kExitUsage ? err : out) << outcome.message << "\n";
    return outcome.exit_code;
  } catch (const std::exception& e) {
    err << "lcdr-mission: " << e.what() << "\n";
    return kExitUsage;
  }
}

}  // namespace lcdr::mission_cli
