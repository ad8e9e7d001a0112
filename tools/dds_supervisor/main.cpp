// lcdr-dds-supervisor: a minimal external supervisor over DDS, for operators and the tests.
// It joins the bridge's domain with the transport of a dds: section (--config: a file with only
// dds:, or a whole lcdr.yaml; --interfaces / --peers override it), prints what it sees and sends
// commands:
//
//   lcdr-dds-supervisor [--domain N] [--config FILE] [security files] watch [--duration S] [--match-timeout S]
//   lcdr-dds-supervisor ... move-to --target X,Y,Z [--max-speed V] [--wait-at TOL]
//   lcdr-dds-supervisor ... circle [--center X,Y,Z] [--radius R] [--duration-s T]
//   lcdr-dds-supervisor ... waypoints --points "X,Y,Z;X,Y,Z"
//   lcdr-dds-supervisor ... stop
//   lcdr-dds-supervisor ... mode HOLD|TRACK|DISABLED
//
// Command options: --id N (default: time and pid; 0 sends a command without id), --kind K
// (send this raw kind octet instead, to exercise the bridge's checks), --raw (numbers may be
// nan/inf, also for tests), --timeout S (wait for the bridge and the ack, default 10 s).
// Every command waits up to --timeout / 2 for a bridge to match (then sends anyway), and prints
// one line
//   ack request_id=N result=ACCEPTED|REJECTED latency_ms=L reason=...
// and exits with one of the codes of kExitCodes (also in --help).
// With --wait-at TOL a MOVE_TO then waits until lcdr/state shows the estimated position within
// TOL [m] of the target ("arrived position=x,y,z after_s=T", exit 0) or exits 4.
//
// watch prints, after --duration S: "state_samples=N rate_hz=R bridge_rate_hz=B lost=L fresh=F
// stale=S estimate_fresh=E deadline_misses=D position_samples=P health_samples=H", the last state, one "process" line per process of the
// last health sample, and one "writer_type TOPIC=TYPE" line per remote writer discovered (the
// type names on the wire). Exit 0 if at least one state sample arrived, else 3.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include <CLI/CLI.hpp>

#include "lcdr/cli/args.h"
#include "lcdr/config/config.h"
#include "lcdr/dds_bridge/dds_endpoint.h"
#include "lcdr/lcmio/node.h"

namespace {

using namespace lcdr;

constexpr const char* kExitCodes = R"(
Exit codes:
  0  command: ACCEPTED (move-to --wait-at: and arrived); watch: at least one lcdr/state sample
  1  command: REJECTED by the bridge (or the controller / planner behind it); the reason is printed
  2  bad arguments, or a config file that cannot be read or is invalid
  3  no bridge: none matched, or no ack within --timeout, or watch saw no lcdr/state; also a DDS
     participant that could not be created (e.g. refused security files). "no bridge matched" is
     printed when discovery found no bridge (same --domain? this host's address among the bridge's
     dds.initial_peers, and the bridge's among --peers?)
  4  move-to --wait-at: accepted, but not within TOL of the target before --timeout)";

// Said whenever discovery found no bridge, with what to check.
void noBridge(const dds_bridge::ParticipantOptions& o, double after_s) {
  std::printf("no bridge matched within %.1f s (domain %d, interfaces %s, peers %s): is lcdr-dds-bridge running on "
              "that domain, with one of these interfaces among its peers and its address among these peers?\n",
              after_s, o.domain_id, dds_bridge::joinAddresses(o.interfaces).c_str(),
              dds_bridge::joinAddresses(o.initial_peers).c_str());
  std::fflush(stdout);
}

const dds_bridge::ParticipantOptions* g_options = nullptr;   // for noBridge() in the helpers
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

void sleepMs(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

// "X,Y,Z" -> vector; with `raw`, strtod as is (nan, inf allowed), else lcdr::cli's strict rules.
Eigen::Vector3d parseVec(const std::string& text, const std::string& option, bool raw) {
  if (!raw) return cli::parseVector3(text, option);
  Eigen::Vector3d v;
  std::stringstream ss(text);
  std::string item;
  for (int i = 0; i < 3; ++i) {
    if (!std::getline(ss, item, ',')) throw cli::ArgumentError(option + ": expected X,Y,Z, got \"" + text + "\"");
    v[i] = std::strtod(item.c_str(), nullptr);
  }
  return v;
}

std::string fmt(const Eigen::Vector3d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.6f,%.6f,%.6f", v.x(), v.y(), v.z());
  return buf;
}

const char* modeName(int m) {
  switch (m) {
    case 0: return "DISABLED";
    case 1: return "HOLD";
    case 2: return "TRACK";
  }
  return "UNKNOWN";
}

void printState(const dds_bridge::StateSample& s) {
  std::printf("last_state seq=%llu controller_fresh=%d mode=%s estimate_fresh=%d health=%d position=%s velocity=%s "
              "desired=%s error=%s tension=%.3f..%.3f planner_request=%lld planner_status=%d progress=%.3f mode_reason=%s\n",
              static_cast<unsigned long long>(s.seq), s.controller_fresh ? 1 : 0, modeName(s.mode), s.estimate_fresh ? 1 : 0,
              s.estimator_health, fmt(s.estimated_position).c_str(), fmt(s.estimated_velocity).c_str(),
              fmt(s.desired_position).c_str(), fmt(s.tracking_error).c_str(), s.min_tension, s.max_tension,
              static_cast<long long>(s.planner_request_id), s.planner_status, s.planner_progress, s.mode_reason.c_str());
}

int watch(dds_bridge::SupervisorEndpoint& ep, double duration_s, double match_timeout_s, double every_s) {
  // The clock starts when a bridge is matched (discovery takes a moment), or after match_timeout_s.
  const auto wait = Clock::now();
  while (!ep.stateMatched() && seconds(wait) < match_timeout_s) sleepMs(10);
  if (!ep.stateMatched()) noBridge(*g_options, match_timeout_s);
  const auto start = Clock::now();
  int states = 0, fresh = 0, stale = 0, estimate_fresh = 0, positions = 0, healths = 0;
  double first_s = -1, last_s = -1;
  dds_bridge::StateSample s, first, last;
  dds_bridge::HealthSample h, last_health;
  Eigen::Vector3d p;
  std::int64_t pu = 0;
  auto next_summary = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(every_s));
  while (duration_s <= 0.0 || seconds(start) < duration_s) {
    if (every_s > 0.0 && Clock::now() >= next_summary) {
      // A running summary (deploy/supervisor.yaml watches for ever).
      next_summary += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(every_s));
      std::printf("watch after_s=%.1f state_samples=%d fresh=%d stale=%d health_samples=%d matched=%d\n", seconds(start),
                  states, fresh, stale, healths, ep.stateMatched() ? 1 : 0);
      if (states > 0) printState(last);
      std::fflush(stdout);
    }
    while (ep.takeState(s)) {
      const double t = seconds(start);
      if (first_s < 0) {
        first_s = t;
        first = s;
      }
      last_s = t;
      ++states;
      (s.estimate_fresh && s.controller_fresh ? fresh : stale)++;
      if (s.estimate_fresh) ++estimate_fresh;
      last = s;
    }
    while (ep.takePosition(p, pu)) ++positions;
    while (ep.takeHealth(h)) {
      ++healths;
      last_health = h;
    }
    sleepMs(2);
  }
  // Rate over the samples after the first (discovery takes a moment).
  // rate_hz: samples received per second of this process's clock; bridge_rate_hz: samples
  // published per second of the bridge's clock (seq and utime of the first and last received);
  // lost = published - received over that span (best effort).
  const double rate = states > 1 && last_s > first_s ? (states - 1) / (last_s - first_s) : 0.0;
  const double span_s = static_cast<double>(last.utime - first.utime) * 1e-6;
  const double published = static_cast<double>(last.seq - first.seq);
  const double bridge_rate = states > 1 && span_s > 0 ? published / span_s : 0.0;
  std::printf("state_samples=%d rate_hz=%.2f bridge_rate_hz=%.2f lost=%.0f fresh=%d stale=%d estimate_fresh=%d "
              "deadline_misses=%d position_samples=%d health_samples=%d\n",
              states, rate, bridge_rate, states > 1 ? published + 1 - states : 0.0, fresh, stale, estimate_fresh,
              ep.stateDeadlineMisses(), positions, healths);
  if (states > 0) printState(last);
  for (const auto& q : last_health.processes) {
    std::printf("process name=%s pid=%d state=%d age_s=%.3f last_error=%s\n", q.name.c_str(), q.pid, q.heartbeat_state,
                q.age_s, q.last_error.c_str());
  }
  for (const auto& [topic, type] : ep.discoveredWriterTypes()) std::printf("writer_type %s=%s\n", topic.c_str(), type.c_str());
  std::fflush(stdout);
  return states > 0 ? 0 : 3;
}

// Waits for the bridge, sends, waits for the ack of `id`. Returns the exit code.
template <class Send>
int sendAndWait(dds_bridge::SupervisorEndpoint& ep, std::int64_t id, double timeout_s, Send send) {
  const auto start = Clock::now();
  bool matched = true;
  while (!ep.commandsMatched()) {
    if (seconds(start) > timeout_s / 2) {
      // Sent anyway (and waited for): a bridge that cannot be matched must ignore it.
      noBridge(*g_options, timeout_s / 2);
      std::printf("sending anyway\n");
      matched = false;
      break;
    }
    sleepMs(10);
  }
  // A moment for the bridge's side of the match (its reader and ack writer) to settle.
  if (matched) sleepMs(100);
  const auto sent = Clock::now();
  send();
  dds_bridge::AckSample a;
  while (seconds(start) < timeout_s) {
    while (ep.takeAck(a)) {
      if (a.request_id != id) continue;
      std::printf("ack request_id=%lld result=%s latency_ms=%.2f reason=%s\n", static_cast<long long>(a.request_id),
                  a.result == dds_bridge::kAccepted ? "ACCEPTED" : "REJECTED", seconds(sent) * 1e3, a.reason.c_str());
      std::fflush(stdout);
      return a.result == dds_bridge::kAccepted ? 0 : 1;
    }
    sleepMs(1);
  }
  std::printf("no ack for request %lld within %.1f s%s\n", static_cast<long long>(id), timeout_s,
              matched ? "" : " (no bridge matched)");
  std::fflush(stdout);
  return 3;
}

int waitAt(dds_bridge::SupervisorEndpoint& ep, const Eigen::Vector3d& target, double tol, double timeout_s) {
  const auto start = Clock::now();
  dds_bridge::StateSample s;
  bool seen = false;
  dds_bridge::StateSample last;
  while (seconds(start) < timeout_s) {
    while (ep.takeState(s)) {
      seen = true;
      last = s;
      if (s.estimate_fresh && (s.estimated_position - target).norm() <= tol) {
        std::printf("arrived position=%s after_s=%.3f\n", fmt(s.estimated_position).c_str(), seconds(start));
        std::fflush(stdout);
        return 0;
      }
    }
    sleepMs(2);
  }
  std::printf("not arrived within %.1f s\n", timeout_s);
  if (seen) printState(last);
  return 4;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lcdr-dds-supervisor: watch the LCDR and send it commands over DDS", "lcdr-dds-supervisor"};
  app.footer(kExitCodes);
  app.require_subcommand(1);
  std::string config_path = LCDR_DEFAULT_CONFIG;
  int domain = -1;
  config::DdsSecurityConfig sec;
  double deadline_ms = 1000.0;
  app.add_option("--config", config_path, "a file with a dds: section (only that, or a whole lcdr.yaml): transport")
      ->capture_default_str();
  std::string interfaces, peers;
  app.add_option("--interfaces", interfaces, "IPv4 addresses to bind to, comma-separated (default: dds.interfaces)");
  app.add_option("--peers", peers, "IPv4 discovery peers, comma-separated: the bridge's host (default: dds.initial_peers)");
  app.add_option("--domain", domain, "DDS domain id (default: dds.domain_id)")->check(CLI::Range(0, 232));
  app.add_option("--deadline-ms", deadline_ms, "requested deadline of lcdr/state")->capture_default_str();
  app.add_option("--ca", sec.identity_ca, "DDS-Security: identity and permissions CA certificate (PEM)");
  app.add_option("--cert", sec.identity_certificate, "DDS-Security: this participant's certificate");
  app.add_option("--key", sec.private_key, "DDS-Security: this participant's private key");
  app.add_option("--governance", sec.governance, "DDS-Security: signed governance (.p7s)");
  app.add_option("--permissions", sec.permissions, "DDS-Security: signed permissions (.p7s)");

  double duration = 3.0, match_timeout = 5.0, every = 0.0;
  auto* watch_cmd = app.add_subcommand("watch", "print what lcdr/state, lcdr/health, rt/lcdr/position show");
  watch_cmd->add_option("--duration", duration, "how long [s], from when a bridge is matched; 0 = until stopped")
      ->capture_default_str();
  watch_cmd->add_option("--every", every, "also print a summary line every S seconds (0 = only at the end)")
      ->check(CLI::Range(0.0, 86400.0));
  watch_cmd->add_option("--match-timeout", match_timeout, "wait this long for a bridge [s]")->capture_default_str();

  std::int64_t id = 0;
  bool id_given = false;
  int raw_kind = -1;
  bool raw = false;
  double timeout = 10.0;
  std::string target, center, points;
  double radius = 0.0, circle_duration = 0.0, max_speed = 0.0, wait_tol = -1.0;
  std::string mode_name;
  std::vector<CLI::App*> commands;
  auto common = [&](CLI::App* c) {
    c->add_option("--id", id, "request id (default: time and pid; 0 = none)")->each([&](const std::string&) { id_given = true; });
    c->add_option("--kind", raw_kind, "send this raw kind octet instead (tests)");
    c->add_flag("--raw", raw, "numbers may be nan/inf (tests)");
    c->add_option("--timeout", timeout, "wait for bridge and ack [s]")->capture_default_str();
    commands.push_back(c);
    return c;
  };
  auto* move_cmd = common(app.add_subcommand("move-to", "MOVE_TO a target"));
  move_cmd->add_option("--target", target, "X,Y,Z [m]")->required();
  move_cmd->add_option("--max-speed", max_speed, "[m/s], 0 = default");
  move_cmd->add_option("--wait-at", wait_tol, "after ACCEPTED wait until within this distance [m]");
  auto* circle_cmd = common(app.add_subcommand("circle", "one CIRCLE (defaults: the paper's)"));
  circle_cmd->add_option("--center", center, "X,Y,Z [m]");
  circle_cmd->add_option("--radius", radius, "[m]");
  circle_cmd->add_option("--duration-s", circle_duration, "[s]");
  circle_cmd->add_option("--max-speed", max_speed, "[m/s]");
  auto* wp_cmd = common(app.add_subcommand("waypoints", "WAYPOINTS"));
  wp_cmd->add_option("--points", points, "\"X,Y,Z;X,Y,Z;...\"")->required();
  wp_cmd->add_option("--max-speed", max_speed, "[m/s]");
  auto* stop_cmd = common(app.add_subcommand("stop", "STOP"));
  auto* mode_cmd = common(app.add_subcommand("mode", "controller mode request"));
  mode_cmd->add_option("mode", mode_name, "HOLD, TRACK or DISABLED")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  dds_bridge::MissionCommand mission;
  dds_bridge::ModeCommand mode;
  bool is_mode = false;
  try {
    if (!id_given) id = (lcmio::wallUtime() / 1000) * 100 + getpid() % 100;
    mission.request.request_id = id;
    mission.requester = "lcdr-dds-supervisor pid " + std::to_string(getpid());
    if (move_cmd->parsed()) {
      mission.kind = 1;
      mission.request.target_O = parseVec(target, "--target", raw);
    } else if (circle_cmd->parsed()) {
      mission.kind = 2;
      if (!center.empty()) mission.request.center_O = parseVec(center, "--center", raw);
      mission.request.radius_m = radius;
      mission.request.duration_s = circle_duration;
    } else if (wp_cmd->parsed()) {
      mission.kind = 3;
      std::stringstream ss(points);
      std::string item;
      while (std::getline(ss, item, ';')) {
        if (!item.empty()) mission.request.waypoints_O.push_back(parseVec(item, "--points", raw));
      }
    } else if (stop_cmd->parsed()) {
      mission.kind = 4;
    } else if (mode_cmd->parsed()) {
      is_mode = true;
      mode.request_id = id;
      mode.requester = mission.requester;
      mode.mode = dds_bridge::parseModeName(mode_name);
      if (mode.mode < 0 && raw_kind < 0) throw cli::ArgumentError("mode: expected HOLD, TRACK or DISABLED, got '" + mode_name + "'");
      if (raw_kind >= 0) mode.mode = raw_kind;
    }
    mission.request.max_speed_mps = max_speed;
    if (raw_kind >= 0 && !is_mode) mission.kind = raw_kind;
    if (mission.kind >= 1 && mission.kind <= 4) mission.request.kind = static_cast<planning::MissionKind>(mission.kind);
  } catch (const cli::ArgumentError& e) {
    std::cerr << "lcdr-dds-supervisor: " << e.what() << "\n";
    return 2;
  }

  config::DdsConfig dds;
  try {
    dds = config::loadDdsConfig(config_path);
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-dds-supervisor: " << e.what() << "\n";
    return 2;
  }
  if (!sec.identity_ca.empty()) sec.permissions_ca = sec.identity_ca;
  try {
    dds_bridge::ParticipantOptions options = dds_bridge::participantOptions(dds, "lcdr-dds-supervisor", domain);
    options.security = sec;   // the supervisor's own credentials, never the bridge's
    try {
      dds_bridge::overrideTransport(options, interfaces, peers);
    } catch (const std::invalid_argument& e) {
      std::cerr << "lcdr-dds-supervisor: " << e.what() << "\n";
      return 2;
    }
    g_options = &options;
    dds_bridge::SupervisorEndpoint ep(options, deadline_ms);
    if (watch_cmd->parsed()) return watch(ep, duration, match_timeout, every);
    const Eigen::Vector3d goal = mission.request.target_O;
    const int code = is_mode ? sendAndWait(ep, id, timeout, [&] { ep.sendMode(mode); })
                             : sendAndWait(ep, id, timeout, [&] { ep.sendMission(mission); });
    if (code == 0 && move_cmd->parsed() && wait_tol > 0.0) return waitAt(ep, goal, wait_tol, timeout);
    return code;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-dds-supervisor: " << e.what() << "\n";
    return 3;
  }
}
