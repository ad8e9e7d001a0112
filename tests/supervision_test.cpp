// lcdr-launch supervising a real deployment (the simulator in real time and the control
// chain), through HEARTBEAT and the children's exits (LCM slots 53..55):
//   - a child with `restart: on-failure`, killed, is restarted and its heartbeat returns
//     (new pid); `lcdr-launch --status` shows every process RUNNING;
//   - a required child without a policy, killed, is reported and the deployment is
//     stopped cleanly (exit 1, nothing left);
//   - a child that stops heart-beating (SIGSTOP) is reported and the deployment stopped;
//   - after SIGTERM, no process of the deployment is left.
#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

using namespace std::chrono_literals;

bool alive(pid_t pid) { return testing::processAlive(pid); }

// The chain with the simulator in real time; `planner_restart` for the planner's entry.
std::string writeManifest(const std::string& dir, int slot, const std::string& planner_restart) {
  const std::string path = dir + "/deploy.yaml";
  std::ofstream(path) << "lcm_url: \"" << testing::privateLcmUrl(slot) << "\"\n"
                      << "processes:\n"
                      << "  - name: sim\n"
                      << "    command: [lcdr-sim, --mode, realtime, --config, \"${LCDR_CONFIG}\"]\n"
                      << "  - name: estimator\n"
                      << "    command: [lcdr-estimator, --config, \"${LCDR_CONFIG}\", --cable-model, ideal]\n"
                      << "  - name: controller\n"
                      << "    command: [lcdr-controller, --config, \"${LCDR_CONFIG}\"]\n"
                      << "    heartbeat_timeout_s: 0.5\n"
                      << "  - name: planner\n"
                      << "    command: [lcdr-planner, --config, \"${LCDR_CONFIG}\"]\n"
                      << planner_restart;
  return path;
}

// Listens to HEARTBEAT on a URL in a thread: the newest pid per process name.
class HeartbeatWatcher {
 public:
  explicit HeartbeatWatcher(const std::string& url) : node_("test", url) {
    node_.subscribe<heartbeat_t>(channels::HEARTBEAT, [this](const heartbeat_t& h) {
      std::lock_guard<std::mutex> lock(mutex_);
      pids_[h.name] = h.pid;
      all_pids_.insert(h.pid);
    });
    thread_ = std::thread([this] {
      while (!stop_) node_.handle(20);
    });
  }
  ~HeartbeatWatcher() {
    stop_ = true;
    thread_.join();
  }
  pid_t pid(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = pids_.find(name);
    return it == pids_.end() ? -1 : it->second;
  }
  std::set<pid_t> allPids() {
    std::lock_guard<std::mutex> lock(mutex_);
    return all_pids_;
  }
  bool waitFor(const std::string& name, const std::function<bool(pid_t)>& ok, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      const pid_t p = pid(name);
      if (p > 0 && ok(p)) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }

 private:
  lcmio::Node node_;
  std::mutex mutex_;
  std::map<std::string, pid_t> pids_;
  std::set<pid_t> all_pids_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

bool waitForText(testing::ChildProcess& p, const std::string& text, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (p.log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

TEST(Supervision, AKilledChildWithRestartPolicyIsRestartedAndHeartBeatsAgain) {
  testing::TempDir dir;
  const std::string url = testing::privateLcmUrl(53);
  HeartbeatWatcher hb(url);
  testing::ChildProcess launch({testing::binary("lcdr-launch"),
                                writeManifest(dir.path(), 53,
                                              "    restart: on-failure\n    restart_limit: 2\n"
                                              "    restart_backoff_s: 0.2\n"),
                                "--status-interval", "0.5"},
                               dir.path() + "/launch.log");
  for (const char* name : {"sim", "estimator", "controller", "planner"})
    ASSERT_TRUE(hb.waitFor(name, [](pid_t) { return true; }, 15s)) << name << "\n" << launch.log();
  const pid_t first = hb.pid("planner");
  ASSERT_EQ(::kill(first, SIGKILL), 0);
  ASSERT_TRUE(hb.waitFor("planner", [&](pid_t p) { return p != first; }, 10s)) << launch.log();
  EXPECT_TRUE(waitForText(launch, "restarted 'planner'", 2s)) << launch.log();
  EXPECT_NE(launch.log().find("'planner' (pid " + std::to_string(first) +
                              ") was killed by SIGKILL; restarting it in 0.20 s (restart 1 of 2)"),
            std::string::npos)
      << launch.log();
  EXPECT_TRUE(launch.running()) << launch.log();
  // The periodic status line shows the restart.
  EXPECT_TRUE(waitForText(launch, "planner RUNNING pid " + std::to_string(hb.pid("planner")) + " (1 restart)", 3s))
      << launch.log();
  EXPECT_NE(launch.log().find("lcdr-launch: status: sim RUNNING pid"), std::string::npos) << launch.log();

  // --status: every process of the deployment, RUNNING, with its rates.
  std::string status;
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-launch"), "--status", "--lcm-url", url, "--listen", "1.5"},
                                &status, 10s),
            0);
  std::printf("%s", status.c_str());
  for (const char* name : {"sim", "estimator", "controller", "planner"}) {
    EXPECT_NE(status.find(name), std::string::npos) << status;
  }
  EXPECT_NE(status.find("RUNNING"), std::string::npos) << status;
  EXPECT_NE(status.find("tx_CABLE_STATE"), std::string::npos) << status;   // the simulator's rate

  // SIGTERM: exit 0, and nothing of the deployment is left (the killed planner included).
  EXPECT_EQ(launch.stop(10s), 0) << launch.log();
  for (pid_t p : hb.allPids()) EXPECT_FALSE(alive(p)) << "pid " << p << " left behind\n" << launch.log();
}

TEST(Supervision, AKilledRequiredChildWithoutPolicyStopsTheDeployment) {
  testing::TempDir dir;
  HeartbeatWatcher hb(testing::privateLcmUrl(54));
  testing::ChildProcess launch({testing::binary("lcdr-launch"), writeManifest(dir.path(), 54, "")},
                               dir.path() + "/launch.log");
  for (const char* name : {"sim", "estimator", "controller", "planner"})
    ASSERT_TRUE(hb.waitFor(name, [](pid_t) { return true; }, 15s)) << name << "\n" << launch.log();
  const pid_t estimator = hb.pid("estimator");
  ASSERT_EQ(::kill(estimator, SIGKILL), 0);
  int code = -1;
  ASSERT_TRUE(launch.wait(15s, &code)) << launch.log();
  EXPECT_EQ(code, 1) << launch.log();
  EXPECT_NE(launch.log().find("required process 'estimator' (pid " + std::to_string(estimator) +
                              ") was killed by SIGKILL; stopping the deployment"),
            std::string::npos)
      << launch.log();
  for (pid_t p : hb.allPids()) EXPECT_FALSE(alive(p)) << "pid " << p << " left behind\n" << launch.log();
}

TEST(Supervision, AChildThatStopsHeartBeatingIsReportedAndTheDeploymentStopped) {
  testing::TempDir dir;
  HeartbeatWatcher hb(testing::privateLcmUrl(55));
  testing::ChildProcess launch({testing::binary("lcdr-launch"), writeManifest(dir.path(), 55, "")},
                               dir.path() + "/launch.log");
  for (const char* name : {"sim", "estimator", "controller", "planner"})
    ASSERT_TRUE(hb.waitFor(name, [](pid_t) { return true; }, 15s)) << name << "\n" << launch.log();
  const pid_t controller = hb.pid("controller");
  ASSERT_EQ(::kill(controller, SIGSTOP), 0);   // alive, but silent: hung
  int code = -1;
  const bool ended = launch.wait(15s, &code);
  if (!ended) ::kill(controller, SIGCONT);
  ASSERT_TRUE(ended) << launch.log();
  EXPECT_EQ(code, 1) << launch.log();
  EXPECT_NE(launch.log().find("required process 'controller' (pid " + std::to_string(controller) +
                              ") stopped heart-beating"),
            std::string::npos)
      << launch.log();
  for (pid_t p : hb.allPids()) EXPECT_FALSE(alive(p)) << "pid " << p << " left behind\n" << launch.log();
}

}  // namespace
}  // namespace lcdr
