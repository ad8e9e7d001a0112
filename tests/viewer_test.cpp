// lcdr-viewer end to end: deploy/sim.yaml (with its viewer) running the paper's circle in real
// time, the page in Debian's headless chromium driven by puppeteer-core
// (tools/viewer/web/test/e2e.mjs): no console errors, frames at >= 30 Hz, the platform shown
// where POSE_ESTIMATE put it (within 1 mm), a screenshot (build/viewer/lcdr-viewer.png). Then
// bad input against the live viewer (50 clients at once, malformed frames, unknown paths), and
// the loop's latency with and without a browser (printed, not asserted). A recorded log played
// with --log (pause, seek), operator control on and off, and argument errors.
//
// LCM slots 96..98 (tests/CMakeLists.txt); DDS domain 197 for the bridge in sim.yaml.
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <regex>
#include <thread>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/testing/process.h"
#include "ws_client.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace lcdr;
namespace lt = lcdr::testing;
using namespace lcdr::viewer::test_client;
using Clock = std::chrono::steady_clock;

constexpr int kSlotCircle = 96;
constexpr int kSlotLog = 97;
constexpr int kSlotControl = 98;
constexpr double kPositionTol_m = 1e-3;   // what the page shows vs POSE_ESTIMATE

int freePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

bool waitHttp(int port, std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (status(get(port, "GET / HTTP/1.1")) == 200) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return false;
}

// What the test hears on the bus itself: every POSE_ESTIMATE by its sensor time, and the loop
// latency CABLE_STATE -> CABLE_CMD on the test's receive clock.
class BusListener {
 public:
  explicit BusListener(const std::string& url) : lcm_(url) {
    lcm_.subscribe(channels::POSE_ESTIMATE, &BusListener::onPose, this);
    lcm_.subscribe(channels::CABLE_STATE, &BusListener::onState, this);
    lcm_.subscribe(channels::CABLE_CMD, &BusListener::onCmd, this);
    lcm_.subscribe(channels::HEARTBEAT, &BusListener::onHeartbeat, this);
    thread_ = std::thread([this] {
      while (!stop_) lcm_.handleTimeout(50);
    });
  }
  ~BusListener() {
    stop_ = true;
    thread_.join();
  }
  bool pose(std::int64_t sensor_utime, Eigen::Vector3d* p) {
    std::lock_guard<std::mutex> l(m_);
    auto it = poses_.find(sensor_utime);
    if (it == poses_.end()) return false;
    *p = it->second;
    return true;
  }
  std::size_t poses() {
    std::lock_guard<std::mutex> l(m_);
    return poses_.size();
  }
  void clearLatency() {
    std::lock_guard<std::mutex> l(m_);
    latencies_.clear();
  }
  std::string latencyFigure() {
    std::lock_guard<std::mutex> l(m_);
    if (latencies_.empty()) return "no samples";
    std::vector<double> v = latencies_;
    std::sort(v.begin(), v.end());
    char buf[160];
    std::snprintf(buf, sizeof buf, "p50 %.0f us, p99 %.0f us, max %.0f us over %zu commands", v[v.size() / 2],
                  v[std::min(v.size() - 1, v.size() * 99 / 100)], v.back(), v.size());
    return buf;
  }
  std::string simLatencyCounters() {
    std::lock_guard<std::mutex> l(m_);
    return sim_counters_;
  }

 private:
  void onPose(const lcm::ReceiveBuffer*, const std::string&, const pose_estimate_t* m) {
    std::lock_guard<std::mutex> l(m_);
    poses_[m->sensor_utime] = Eigen::Vector3d(m->position_m[0], m->position_m[1], m->position_m[2]);
    while (poses_.size() > 120000) poses_.erase(poses_.begin());
  }
  void onState(const lcm::ReceiveBuffer*, const std::string&, const cable_state_t* m) {
    std::lock_guard<std::mutex> l(m_);
    state_rx_[m->utime] = Clock::now();
    while (state_rx_.size() > 512) state_rx_.erase(state_rx_.begin());
  }
  void onCmd(const lcm::ReceiveBuffer*, const std::string&, const cable_cmd_t* m) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> l(m_);
    auto it = state_rx_.find(m->sensor_utime);
    if (it != state_rx_.end()) {
      latencies_.push_back(std::chrono::duration<double, std::micro>(now - it->second).count());
    }
  }
  void onHeartbeat(const lcm::ReceiveBuffer*, const std::string&, const heartbeat_t* m) {
    if (m->name != "sim") return;
    std::string s;
    for (int i = 0; i < m->num_counters; ++i) {
      if (m->counter_names[i].find("latency") != std::string::npos || m->counter_names[i] == "missed_deadlines") {
        s += m->counter_names[i] + "=" + std::to_string(m->counter_values[i]) + " ";
      }
    }
    std::lock_guard<std::mutex> l(m_);
    sim_counters_ = s;
  }

  lcm::LCM lcm_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex m_;
  std::map<std::int64_t, Eigen::Vector3d> poses_;
  std::map<std::int64_t, Clock::time_point> state_rx_;
  std::vector<double> latencies_;
  std::string sim_counters_;
};

std::string e2eScript() { return std::string(LCDR_SOURCE_DIR) + "/tools/viewer/web/test/e2e.mjs"; }

TEST(Viewer, CircleInHeadlessChromiumAgainstSimYaml) {
  ASSERT_NE(std::string(LCDR_CHROMIUM), "") << "chromium is missing: run scripts/setup";
  ASSERT_NE(std::string(LCDR_NODE), "") << "node is missing: run scripts/setup";
  ASSERT_TRUE(fs::exists(std::string(LCDR_SOURCE_DIR) + "/tools/viewer/web/node_modules/puppeteer-core"))
      << "puppeteer-core is missing: run scripts/setup (npm ci in tools/viewer/web)";
  lt::TempDir dir;
  const std::string url = lt::privateLcmUrl(kSlotCircle);
  const int port = freePort();
  lt::ChildProcess launch({lt::binary("lcdr-launch"), std::string(LCDR_SOURCE_DIR) + "/deploy/sim.yaml",
                                "--lcm-url", url, "--set", "SIM_MODE=realtime", "--set", "DDS_DOMAIN=197", "--set",
                                "VIEWER_PORT=" + std::to_string(port)},
                               dir.path() + "/launch.log");
  BusListener bus(url);
  ASSERT_TRUE(waitHttp(port, std::chrono::seconds(30))) << launch.log();
  // The chain is up when the estimator answers (the planner needs an estimate for its clock).
  for (int i = 0; i < 300 && bus.poses() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_GT(bus.poses(), 0u) << launch.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  // The loop without a browser (the platform at rest).
  bus.clearLatency();
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const std::string without = bus.latencyFigure();

  // The page in chromium; once it shows frames, the circle, which it watches to the end. The
  // browser (a software WebGL renderer here, on the operator's machine in a deployment) runs
  // niced: it only watches, and the realtime chain shares the two cores with it.
  bus.clearLatency();
  const std::string shot = dir.path() + "/viewer.png";
  const auto t0 = Clock::now();
  lt::ChildProcess page({"/usr/bin/nice", "-n", "10", LCDR_NODE, e2eScript(), "--browser", LCDR_CHROMIUM, "--url",
                         "http://127.0.0.1:" + std::to_string(port) + "/", "--screenshot", shot, "--seconds", "9"},
                        dir.path() + "/page.log");
  while (page.running() && page.log().find("e2e: page ready") == std::string::npos &&
         Clock::now() - t0 < std::chrono::seconds(200)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_NE(page.log().find("e2e: page ready"), std::string::npos) << page.log();
  std::string out;
  ASSERT_EQ(lt::runCommand({lt::binary("lcdr-mission"), "--lcm-url", url, "--timeout", "10", "circle"}, &out), 0)
      << out << launch.log();
  int page_exit = -1;
  ASSERT_TRUE(page.wait(std::chrono::seconds(120), &page_exit)) << page.log();
  EXPECT_EQ(page_exit, 0) << page.log();
  const double browser_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string with = bus.latencyFigure();
  const std::string page_log = page.log();
  const std::size_t line = page_log.rfind("{\"console_errors\"");
  ASSERT_NE(line, std::string::npos) << page_log;
  out = page_log.substr(line, page_log.find('\n', line) - line);
  const json r = json::parse(out);
  EXPECT_TRUE(r["console_errors"].empty()) << r["console_errors"].dump(1);
  ASSERT_GE(r["samples"].size(), 2u) << out;

  // The frame rate over the whole sampling (frames counted by the page, on the page's clock),
  // and the position shown at each sample.
  const json& first = r["samples"].front();
  const json& final_sample = r["samples"].back();
  const double rate_hz = (final_sample["frames"].get<double>() - first["frames"].get<double>()) /
                         ((final_sample["now_ms"].get<double>() - first["now_ms"].get<double>()) * 1e-3);
  int matched = 0;
  double worst_m = 0.0;
  for (std::size_t i = 0; i < r["samples"].size(); ++i) {
    const json& s = r["samples"][i];
    ASSERT_TRUE(s["estimate_shown"].is_array()) << s.dump();
    Eigen::Vector3d p;
    if (!bus.pose(s["estimate_sensor_utime"].get<std::int64_t>(), &p)) continue;
    Eigen::Vector3d shown(s["estimate_shown"][0].get<double>(), s["estimate_shown"][1].get<double>(),
                          s["estimate_shown"][2].get<double>());
    worst_m = std::max(worst_m, (shown - p).norm());
    ++matched;
  }
  const json& last = r["samples"].back();
  std::printf("viewer: page %.1f s in chromium; WebSocket frames at %.1f Hz; %d positions compared, worst %.2e m; "
              "path %d points, trail %d, %d events, processes %s\n",
              browser_s, rate_hz, matched, worst_m, last["pathPoints"].get<int>(), last["trailPoints"].get<int>(),
              last["events"].get<int>(), last["processes"].dump().c_str());
  EXPECT_GE(rate_hz, 30.0);
  EXPECT_GE(matched, 2);
  EXPECT_LE(worst_m, kPositionTol_m);
  EXPECT_GT(last["pathPoints"].get<int>(), 100);
  EXPECT_GT(last["trailPoints"].get<int>(), 100);
  EXPECT_EQ(last["cables_drawn"].get<int>(), 9);
  // Every process of the deployment is shown with its HEARTBEAT state (which one depends on how
  // the loaded machine treats the chain: DEGRADED is a state shown too), none SILENT.
  for (const std::string name : {"sim", "estimator", "controller", "planner", "viewer"}) {
    bool shown = false;
    for (const json& p : last["processes"]) {
      const std::string entry = p.get<std::string>();
      if (entry.rfind(name + ":", 0) == 0) shown = entry != name + ":SILENT";
    }
    EXPECT_TRUE(shown) << name << " in " << last["processes"].dump();
  }
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 20000u);
  fs::create_directories(std::string(LCDR_BINARY_DIR) + "/viewer");
  fs::copy_file(shot, std::string(LCDR_BINARY_DIR) + "/viewer/lcdr-viewer.png", fs::copy_options::overwrite_existing);

  // Bad input against the live viewer: 50 clients at once, malformed frames, unknown paths.
  bus.clearLatency();
  std::vector<int> clients;
  for (int i = 0; i < 50; ++i) clients.push_back(wsOpen(port, ""));
  int connected = 0, served = 0;
  for (int fd : clients) {
    connected += fd >= 0;
    if (fd >= 0 && wsRead(fd).find("\"type\":\"frame\"") != std::string::npos) ++served;
  }
  EXPECT_EQ(connected, 50);
  EXPECT_EQ(served, 50);
  for (const std::string& frame : {wsFrame(0x81, "not json"), wsFrame(0x81, R"({"cmd":"hold"})"), wsFrame(0x81, "x", false),
                                   wsFrame(0x83, "bad opcode"), std::string("\x81\xff\x7f\xff\xff\xff\xff\xff\xff\xff\x01\x02\x03\x04", 14)}) {
    const int fd = wsOpen(port, "");
    ASSERT_GE(fd, 0);
    sendAll(fd, frame);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ::close(fd);
  }
  for (const char* path : {"/nope", "/../../etc/passwd", "/three/../../CMakeCache.txt", "/ws/../index.html"}) {
    EXPECT_EQ(status(get(port, std::string("GET ") + path + " HTTP/1.1")), 404) << path;
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  for (int fd : clients) {
    if (fd >= 0) ::close(fd);
  }
  const std::string under_load = bus.latencyFigure();
  EXPECT_EQ(status(get(port, "GET / HTTP/1.1")), 200);
  const int after = wsOpen(port, "");
  ASSERT_GE(after, 0);
  EXPECT_NE(wsRead(after).find("\"full\":true"), std::string::npos);
  ::close(after);
  EXPECT_TRUE(launch.running()) << launch.log();
  std::printf("loop latency CABLE_STATE -> CABLE_CMD on the test's receive clock: without a browser %s; with the page "
              "in chromium %s; with 50 clients and bad frames %s\nsim HEARTBEAT: %s\n",
              without.c_str(), with.c_str(), under_load.c_str(), bus.simLatencyCounters().c_str());
  const std::string log = launch.log();
  EXPECT_EQ(log.find("viewer: restart"), std::string::npos) << log;
  EXPECT_NE(log.find("lcdr-viewer: serving http://127.0.0.1:" + std::to_string(port)), std::string::npos) << log;
}

// A log written here (a platform moving along x at 0.1 m/s for 4 s, HOLD at 2 s), played with
// --log: pause, seek back and forth, the estimate shown at the seek time, the HOLD event.
TEST(Viewer, LogPlaybackPauseAndSeek) {
  lt::TempDir dir;
  const std::string path = dir.path() + "/run.lcmlog";
  {
    lcm::LogFile log(path, "w");
    ASSERT_TRUE(log.good());
    const std::int64_t t0 = 1700000000000000;
    for (int k = 0; k <= 4000; k += 5) {   // 200 Hz for 4 s
      pose_estimate_t p{};
      p.sensor_utime = p.utime = 1000 * k;
      p.position_m[0] = 5e-5 * k;   // inside the workspace box (+0.1 m margin): the readers' contract
      p.position_m[2] = -0.4;
      p.excluded_winch = -1;
      p.num_winches = 6;
      p.residual_m.assign(6, 0.0);
      controller_status_t s{};
      s.sensor_utime = p.sensor_utime;
      s.mode = k < 2000 ? controller_status_t::MODE_TRACK : controller_status_t::MODE_HOLD;
      s.mode_reason = k < 2000 ? "tracking" : "test HOLD";
      s.desired_position_m[0] = s.estimated_position_m[0] = p.position_m[0];
      s.desired_position_m[2] = s.estimated_position_m[2] = -0.4;
      for (auto [channel, size, bytes] : {std::tuple<const char*, int, std::vector<std::uint8_t>>{
                                              channels::POSE_ESTIMATE, p.getEncodedSize(), {}},
                                          std::tuple<const char*, int, std::vector<std::uint8_t>>{
                                              channels::CONTROLLER_STATUS, s.getEncodedSize(), {}}}) {
        bytes.resize(static_cast<std::size_t>(size));
        if (std::string(channel) == channels::POSE_ESTIMATE) p.encode(bytes.data(), 0, size);
        else s.encode(bytes.data(), 0, size);
        lcm::LogEvent e{};
        e.timestamp = t0 + 1000 * k;
        e.channel = channel;
        e.datalen = size;
        e.data = bytes.data();
        ASSERT_EQ(log.writeEvent(&e), 0);
      }
    }
  }
  const int port = freePort();
  lt::ChildProcess viewer({lt::binary("lcdr-viewer"), "--log", path, "--port", std::to_string(port), "--paused"},
                               dir.path() + "/viewer.log", {"LCM_DEFAULT_URL=" + lt::privateLcmUrl(kSlotLog)});
  ASSERT_TRUE(waitHttp(port, std::chrono::seconds(15))) << viewer.log();
  const int fd = wsOpen(port, "");
  ASSERT_GE(fd, 0);
  const auto frameWhere = [&](const std::function<bool(const json&)>& ok) {
    for (int i = 0; i < 300; ++i) {
      const std::string text = wsRead(fd);
      if (text.empty()) break;
      const json f = json::parse(text, nullptr, false);
      if (f.is_object() && f.value("type", "") == "frame" && ok(f)) return f;
    }
    return json();
  };
  json f = frameWhere([](const json& j) { return j.contains("app"); });
  ASSERT_TRUE(f.is_object());
  EXPECT_NEAR(f["app"]["log"]["duration_s"].get<double>(), 4.0, 1e-9);
  EXPECT_FALSE(f["app"]["log"]["playing"].get<bool>());
  sendAll(fd, wsFrame(0x81, R"({"cmd":"seek","t_s":3.0})"));
  f = frameWhere([](const json& j) { return j.contains("estimate") && j["estimate"]["sensor_utime"] == 3000000; });
  ASSERT_TRUE(f.is_object()) << "no frame at t = 3 s";
  EXPECT_NEAR(f["estimate"]["p_OM"][0].get<double>(), 0.15, 1e-12);
  EXPECT_EQ(f["controller"]["mode"], "HOLD");
  // Back to 1 s: the scene starts over (a full frame) with the state at 1 s and no HOLD yet.
  sendAll(fd, wsFrame(0x81, R"({"cmd":"seek","t_s":1.0})"));
  f = frameWhere([](const json& j) { return j["full"].get<bool>(); });
  ASSERT_TRUE(f.is_object());
  EXPECT_EQ(f["estimate"]["sensor_utime"], 1000000);
  EXPECT_EQ(f["controller"]["mode"], "TRACK");
  EXPECT_TRUE(f["events"].empty());
  // The history of 0..1 s again: ~30 samples (30 Hz of sensor time, on the 200 Hz estimates).
  EXPECT_NEAR(static_cast<double>(f["history"].size()), 30.0, 3.0);
  EXPECT_EQ(f["history"].front()[0].get<double>(), 0.0);
  EXPECT_LE(f["history"].back()[0].get<double>(), 1.0);
  // Play at 4x: the HOLD at 2 s arrives as an event.
  sendAll(fd, wsFrame(0x81, R"({"cmd":"speed","value":4})"));
  sendAll(fd, wsFrame(0x81, R"({"cmd":"play"})"));
  f = frameWhere([](const json& j) { return !j["events"].empty(); });
  ASSERT_TRUE(f.is_object());
  EXPECT_EQ(f["events"][0]["kind"], "HOLD");
  EXPECT_NEAR(f["events"][0]["t_s"].get<double>(), 2.0, 1e-9);
  sendAll(fd, wsFrame(0x81, R"({"cmd":"seek","t_s":99})"));
  std::string reply;
  for (int i = 0; i < 300 && reply.find("\"error\"") == std::string::npos; ++i) reply = wsRead(fd);
  EXPECT_NE(reply.find("seek time must be in [0, 4"), std::string::npos) << reply;
  ::close(fd);
  EXPECT_TRUE(viewer.running());
}

// HOLD from the page reaches the bus as CONTROL_MODE only with --enable-control.
TEST(Viewer, OperatorHoldOnlyWhenEnabled) {
  lt::TempDir dir;
  const std::string url = lt::privateLcmUrl(kSlotControl);
  lcm::LCM lcm(url);
  std::atomic<int> holds{0};
  struct Sub {
    std::atomic<int>* holds;
    void on(const lcm::ReceiveBuffer*, const std::string&, const control_mode_t* m) {
      if (m->mode == control_mode_t::MODE_HOLD) ++*holds;
    }
  } sub{&holds};
  lcm.subscribe(channels::CONTROL_MODE, &Sub::on, &sub);
  for (const bool enabled : {false, true}) {
    const int port = freePort();
    std::vector<std::string> argv = {lt::binary("lcdr-viewer"), "--lcm-url", url, "--port", std::to_string(port)};
    if (enabled) argv.push_back("--enable-control");
    lt::ChildProcess viewer(argv, dir.path() + "/viewer.log");
    ASSERT_TRUE(waitHttp(port, std::chrono::seconds(15))) << viewer.log();
    const int fd = wsOpen(port, "");
    ASSERT_GE(fd, 0);
    sendAll(fd, wsFrame(0x81, R"({"cmd":"hold"})"));
    std::string ack;
    for (int i = 0; i < 300 && ack.find("\"ack\"") == std::string::npos; ++i) ack = wsRead(fd);
    EXPECT_NE(ack.find(enabled ? "FORWARDED" : "REJECTED"), std::string::npos) << ack;
    ::close(fd);
    for (int i = 0; i < 20; ++i) lcm.handleTimeout(50);
    EXPECT_EQ(holds.load(), enabled ? 1 : 0);
  }
}

TEST(Viewer, BadArgumentsAreUsageErrors) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--rate-hz", "100"}, {"--port", "70000"}, {"--log", "/nonexistent.lcmlog"},
        {"--log", LCDR_DEFAULT_CONFIG, "--enable-control"}, {"--speed", "2"}, {"--bind", "not-an-address", "--port", "0"},
        {"--config", "/nonexistent.yaml"}}) {
    std::vector<std::string> argv = {lt::binary("lcdr-viewer")};
    argv.insert(argv.end(), args.begin(), args.end());
    std::string out;
    const int code = lt::runCommand(argv, &out, std::chrono::seconds(10));
    EXPECT_NE(code, 0) << args[0];
    EXPECT_LE(code, 2) << args[0];
  }
}

}  // namespace
