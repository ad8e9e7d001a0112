// build/bin/lcdr-launch as a process, on small manifests of /bin/sh children: --dry-run
// (variables, URL override order manifest < $LCM_DEFAULT_URL < --lcm-url), set-up errors
// (exit code 2), prefixed output, stopping on SIGTERM/SIGINT, the endings (a required
// child failing or finishing, a non-required one dying), SIGKILL after the grace period,
// and PR_SET_PDEATHSIG (children die with a SIGKILLed launcher). Children print their
// pid ("pid=$$") so the test can check that none survives.
// LCM port slots 60..69 (tests/CMakeLists.txt); the URLs are only passed around here.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using testing::ChildProcess;
using testing::TempDir;

enum Slot { kManifestUrl = 60, kEnvUrl = 61, kFlagUrl = 62, kRunUrl = 63 };

const std::string kLauncher = testing::binary("lcdr-launch");

bool alive(pid_t pid) { return testing::processAlive(pid); }

bool waitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout = 5000ms) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// The pid child `name` printed as "[name] pid=N", -1 if not yet.
pid_t printedPid(const std::string& output, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(output, m, std::regex("\\[" + name + "\\] pid=([0-9]+)"))) return -1;
  return static_cast<pid_t>(std::stol(m[1]));
}

// A process running `script` in /bin/sh, as a manifest entry.
std::string shellProcess(const std::string& name, const std::string& script, bool required = true) {
  return "  - name: " + name + "\n    command: [/bin/sh, -c, '" + script + "']\n    required: " +
         (required ? "true" : "false") + "\n";
}

class LaunchProcessTest : public ::testing::Test {
 protected:
  // Children of a SIGKILLed launcher are re-parented to this process, which reaps them.
  static void SetUpTestSuite() { ::prctl(PR_SET_CHILD_SUBREAPER, 1); }

  std::string writeManifest(const std::string& processes, const std::string& extra = "") {
    const std::string path = dir_.path() + "/m" + std::to_string(count_++) + ".yaml";
    std::ofstream(path) << "lcm_url: \"" << testing::privateLcmUrl(kManifestUrl) << "\"\n"
                        << extra << "processes:\n"
                        << processes;
    return path;
  }

  // Runs the launcher to completion with `env` ("NAME=VALUE") added and LCM_DEFAULT_URL
  // removed from the environment; stdout and stderr in *output.
  static int run(const std::vector<std::string>& args, std::string* output, const std::vector<std::string>& env = {}) {
    std::vector<std::string> argv = {"/usr/bin/env", "-u", "LCM_DEFAULT_URL"};
    argv.insert(argv.end(), env.begin(), env.end());
    argv.insert(argv.end(), {"/bin/sh", "-c", "exec \"$0\" \"$@\" 2>&1", kLauncher});
    argv.insert(argv.end(), args.begin(), args.end());
    return testing::runCommand(argv, output, 20s);
  }

  // Starts the launcher in the background; its output goes to a log file.
  std::unique_ptr<ChildProcess> launch(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {"/usr/bin/env", "-u", "LCM_DEFAULT_URL", kLauncher};
    argv.insert(argv.end(), args.begin(), args.end());
    return std::make_unique<ChildProcess>(argv, dir_.path() + "/launch" + std::to_string(count_++) + ".log");
  }

  // Waits until the launcher has started everything and each of `names` printed its pid.
  static std::vector<pid_t> startedPids(ChildProcess& launcher, const std::vector<std::string>& names) {
    std::vector<pid_t> pids;
    const bool ok = waitUntil([&] {
      const std::string log = launcher.log();
      if (!contains(log, "lcdr-launch: started ")) return false;
      pids.clear();
      for (const auto& n : names) {
        pids.push_back(printedPid(log, n));
        if (pids.back() <= 0) return false;
      }
      return true;
    });
    EXPECT_TRUE(ok) << launcher.log();
    return ok ? pids : std::vector<pid_t>{};
  }

  TempDir dir_;
  int count_ = 0;
};

const char* kSleeper = "echo pid=$$; exec sleep 30";

TEST_F(LaunchProcessTest, DryRunLcmUrlOrderManifestEnvironmentFlag) {
  const std::string m = writeManifest(shellProcess("a", kSleeper));
  const std::string manifest_url = testing::privateLcmUrl(kManifestUrl);
  const std::string env_url = testing::privateLcmUrl(kEnvUrl);
  const std::string flag_url = testing::privateLcmUrl(kFlagUrl);
  std::string out;
  EXPECT_EQ(run({m, "--dry-run"}, &out), 0) << out;
  EXPECT_TRUE(contains(out, "lcm_url: " + manifest_url + "\n")) << out;
  EXPECT_EQ(run({m, "--dry-run"}, &out, {"LCM_DEFAULT_URL=" + env_url}), 0) << out;
  EXPECT_TRUE(contains(out, "lcm_url: " + env_url + "\n")) << out;
  EXPECT_EQ(run({m, "--dry-run", "--lcm-url", flag_url}, &out, {"LCM_DEFAULT_URL=" + env_url}), 0) << out;
  EXPECT_TRUE(contains(out, "lcm_url: " + flag_url + "\n")) << out;
  EXPECT_EQ(run({m, "--dry-run", "--lcm-url", flag_url}, &out), 0) << out;
  EXPECT_TRUE(contains(out, "lcm_url: " + flag_url + "\n")) << out;
  EXPECT_TRUE(contains(out, "a (required): /bin/sh -c 'echo pid=$$; exec sleep 30'\n")) << out;
  EXPECT_FALSE(contains(out, "started")) << out;   // nothing ran
}

TEST_F(LaunchProcessTest, DryRunSimManifestWithDefaultsEnvironmentAndSet) {
  const std::string sim = std::string(LCDR_DEPLOY_DIR) + "/sim.yaml";
  const std::string bin = std::string(LCDR_BINARY_DIR) + "/bin";   // the launcher's own directory
  std::string out;
  ASSERT_EQ(run({sim, "--dry-run"}, &out), 0) << out;
  EXPECT_TRUE(contains(out, "lcm_url: udpm://239.255.76.67:7667?ttl=0\n")) << out;
  EXPECT_TRUE(contains(out, "sim (required): " + bin + "/lcdr-sim --mode lockstep --cable-model ideal --duration 0 "
                                "--start-pos=0,0,-0.4 --config " LCDR_DEFAULT_CONFIG " --sim-config=\n"))
      << out;
  EXPECT_TRUE(contains(out, "estimator (required, restart on-failure up to 3): " + bin +
                                "/lcdr-estimator --config " LCDR_DEFAULT_CONFIG " --cable-model ideal\n"))
      << out;
  EXPECT_TRUE(contains(out, "controller (not required): " + bin + "/lcdr-controller --config " LCDR_DEFAULT_CONFIG " --cable-model ideal\n"))
      << out;
  EXPECT_TRUE(contains(out, "planner (required, restart on-failure up to 3): " + bin +
                                "/lcdr-planner --config " LCDR_DEFAULT_CONFIG "\n"))
      << out;

  ASSERT_EQ(run({sim, "--dry-run", "--config", "/tmp/other.yaml", "--set", "SIM_MODE=realtime", "--set", "DURATION=5",
                 "--bin-dir", "/opt/lcdr"},
                &out, {"SIM_MODE=lockstep", "CABLE_MODEL=elastic"}),
            0)
      << out;
  EXPECT_TRUE(contains(out, "sim (required): /opt/lcdr/lcdr-sim --mode realtime --cable-model elastic --duration 5 "
                            "--start-pos=0,0,-0.4 --config /tmp/other.yaml --sim-config=\n"))
      << out;
  EXPECT_TRUE(contains(out, "planner (required, restart on-failure up to 3): /opt/lcdr/lcdr-planner --config /tmp/other.yaml\n")) << out;
}

TEST_F(LaunchProcessTest, SetUpErrorsExitWith2AndNameTheProblem) {
  std::string out;
  const std::string bad_restart = writeManifest("  - name: a\n    command: [/bin/true]\n    restart: always\n");
  EXPECT_EQ(run({bad_restart, "--dry-run"}, &out), 2);
  EXPECT_TRUE(contains(out, "lcdr-launch: " + bad_restart + ":5: processes[0] (a).restart must be one of: never, on-failure, got 'always'"))
      << out;
  EXPECT_EQ(run({bad_restart}, &out), 2);   // also without --dry-run, before anything starts

  const std::string undefined = writeManifest("  - name: a\n    command: [/bin/echo, \"${NOPE}\"]\n");
  EXPECT_EQ(run({undefined}, &out), 2);
  EXPECT_TRUE(contains(out, "processes[0] (a).command[1]: undefined variable ${NOPE}")) << out;
  EXPECT_EQ(run({undefined, "--dry-run", "--set", "NOPE=x"}, &out), 0) << out;
  EXPECT_TRUE(contains(out, "a (required): /bin/echo x\n")) << out;
  EXPECT_EQ(run({undefined, "--dry-run"}, &out, {"NOPE=from-env"}), 0) << out;
  EXPECT_TRUE(contains(out, "a (required): /bin/echo from-env\n")) << out;

  EXPECT_EQ(run({undefined, "--set", "NOEQUALS"}, &out), 2);
  EXPECT_TRUE(contains(out, "--set 'NOEQUALS': expected NAME=VALUE")) << out;
  EXPECT_EQ(run({undefined, "--set", "LCDR_CONFIG=x"}, &out), 2);
  EXPECT_TRUE(contains(out, "use --config FILE")) << out;
  EXPECT_EQ(run({dir_.path() + "/missing.yaml"}, &out), 2);
  EXPECT_TRUE(contains(out, "cannot read manifest")) << out;
  EXPECT_EQ(run({undefined, "--no-such-flag"}, &out), 2);
  EXPECT_EQ(run({}, &out), 2);   // no manifest
}

TEST_F(LaunchProcessTest, PrefixesOutputAndStopsEverythingOnSigtermOrSigint) {
  for (const int signal : {SIGTERM, SIGINT}) {
    const std::string m = writeManifest(
        shellProcess("a", "echo pid=$$; echo \"hello from a on $LCM_DEFAULT_URL\"; exec sleep 30") +
        shellProcess("b", "echo pid=$$; echo \"error from b\" >&2; exec sleep 30"));
    const std::string url = testing::privateLcmUrl(kRunUrl);
    auto launcher = launch({m, "--lcm-url", url});
    const std::vector<pid_t> pids = startedPids(*launcher, {"a", "b"});
    ASSERT_EQ(pids.size(), 2u);
    ASSERT_TRUE(waitUntil([&] { return contains(launcher->log(), "[b] error from b"); })) << launcher->log();
    EXPECT_TRUE(alive(pids[0]) && alive(pids[1]));
    const std::string started = "lcdr-launch: started 2 processes of " + m + " on " + url + ": a (pid " +
                                std::to_string(pids[0]) + "), b (pid " + std::to_string(pids[1]) + ")";
    EXPECT_TRUE(contains(launcher->log(), started)) << launcher->log();

    ::kill(launcher->pid(), signal);
    int code = -1;
    ASSERT_TRUE(launcher->wait(5000ms, &code)) << launcher->log();
    EXPECT_EQ(code, 0) << launcher->log();
    EXPECT_FALSE(alive(pids[0]));
    EXPECT_FALSE(alive(pids[1]));
    const std::string log = launcher->log();
    EXPECT_TRUE(contains(log, "[a] hello from a on " + url + "\n")) << log;
    EXPECT_TRUE(contains(log, "lcdr-launch: received " + std::string(signal == SIGTERM ? "SIGTERM" : "SIGINT") +
                                  "; stopping the deployment"))
        << log;
    EXPECT_TRUE(contains(log, "lcdr-launch: 'a' (pid " + std::to_string(pids[0]) + ") was killed by SIGTERM")) << log;
    EXPECT_TRUE(contains(log, "lcdr-launch: all processes stopped; exit code 0")) << log;
  }
}

TEST_F(LaunchProcessTest, RequiredChildFailingStopsTheDeploymentWithNonZeroExit) {
  const std::string m = writeManifest(shellProcess("stays", kSleeper) +
                                      shellProcess("fails", "echo pid=$$; sleep 0.2; echo last words; exit 3"));
  std::string out;
  EXPECT_EQ(run({m}, &out), 1) << out;
  const pid_t stays = printedPid(out, "stays");
  const pid_t fails = printedPid(out, "fails");
  ASSERT_GT(stays, 0) << out;
  EXPECT_FALSE(alive(stays));
  const std::string report = "lcdr-launch: required process 'fails' (pid " + std::to_string(fails) +
                             ") exited with code 3; stopping the deployment";
  EXPECT_TRUE(contains(out, report)) << out;
  EXPECT_LT(out.find("[fails] last words"), out.find(report)) << out;
  EXPECT_TRUE(contains(out, "all processes stopped; exit code 1 (required process 'fails'")) << out;
}

TEST_F(LaunchProcessTest, RequiredChildKilledBySignalIsNamed) {
  const std::string m = writeManifest(shellProcess("stays", kSleeper) + shellProcess("crashes", "sleep 0.2; kill -SEGV $$"));
  std::string out;
  EXPECT_EQ(run({m}, &out), 1) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("required process 'crashes' \\(pid [0-9]+\\) was killed by SIGSEGV")))
      << out;
  EXPECT_FALSE(alive(printedPid(out, "stays")));
}

TEST_F(LaunchProcessTest, RequiredChildFinishingWithZeroEndsTheDeploymentWithZero) {
  const std::string m = writeManifest(shellProcess("stays", kSleeper) + shellProcess("sim", "sleep 0.2; echo done"));
  std::string out;
  const auto t0 = Clock::now();
  EXPECT_EQ(run({m}, &out), 0) << out;
  EXPECT_LT(Clock::now() - t0, 3s);
  EXPECT_TRUE(std::regex_search(out, std::regex("required process 'sim' \\(pid [0-9]+\\) exited with code 0 \\(finished\\)")))
      << out;
  EXPECT_TRUE(contains(out, "[sim] done\n")) << out;
  EXPECT_FALSE(alive(printedPid(out, "stays")));
}

TEST_F(LaunchProcessTest, NonRequiredChildDyingIsReportedAndTheOthersKeepRunning) {
  const std::string m = writeManifest(shellProcess("main", kSleeper) +
                                      shellProcess("helper", "echo pid=$$; sleep 0.1; exit 4", /*required=*/false));
  auto launcher = launch({m});
  const std::vector<pid_t> pids = startedPids(*launcher, {"main", "helper"});
  ASSERT_EQ(pids.size(), 2u);
  const std::string report = "lcdr-launch: process 'helper' (pid " + std::to_string(pids[1]) +
                             ") exited with code 4; it is not required, the others keep running";
  ASSERT_TRUE(waitUntil([&] { return contains(launcher->log(), report); })) << launcher->log();
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(launcher->running()) << launcher->log();
  EXPECT_TRUE(alive(pids[0]));
  ::kill(launcher->pid(), SIGTERM);
  int code = -1;
  ASSERT_TRUE(launcher->wait(5000ms, &code));
  EXPECT_EQ(code, 0) << launcher->log();
  EXPECT_FALSE(alive(pids[0]));
}

TEST_F(LaunchProcessTest, ChildIgnoringSigtermIsKilledAfterTheGracePeriod) {
  const std::string m =
      writeManifest(shellProcess("stubborn", "trap \"\" TERM; echo pid=$$; while :; do sleep 0.05; done"),
                    "stop_grace_ms: 300\n");
  auto launcher = launch({m});
  const std::vector<pid_t> pids = startedPids(*launcher, {"stubborn"});
  ASSERT_EQ(pids.size(), 1u);
  ::kill(launcher->pid(), SIGTERM);
  int code = -1;
  ASSERT_TRUE(launcher->wait(5000ms, &code)) << launcher->log();
  EXPECT_EQ(code, 0);
  EXPECT_FALSE(alive(pids[0]));
  const std::string log = launcher->log();
  const std::string who = "'stubborn' (pid " + std::to_string(pids[0]) + ")";
  EXPECT_TRUE(contains(log, "lcdr-launch: " + who + " did not stop within 300 ms; sending SIGKILL")) << log;
  EXPECT_TRUE(contains(log, "lcdr-launch: " + who + " was killed by SIGKILL")) << log;
}

TEST_F(LaunchProcessTest, SigkilledLauncherTakesItsChildrenAlong) {
  const std::string m = writeManifest(shellProcess("a", kSleeper) + shellProcess("b", kSleeper));
  auto launcher = launch({m});
  const std::vector<pid_t> pids = startedPids(*launcher, {"a", "b"});
  ASSERT_EQ(pids.size(), 2u);
  ::kill(launcher->pid(), SIGKILL);
  ASSERT_TRUE(launcher->wait(2000ms));
  EXPECT_TRUE(waitUntil([&] { return !alive(pids[0]) && !alive(pids[1]); }, 2000ms))
      << "PR_SET_PDEATHSIG did not stop the children";
}

TEST_F(LaunchProcessTest, ProgramThatCannotStartExitsWith1AndStopsTheOthers) {
  const std::string pid_file = dir_.path() + "/first.pid";
  const std::string m = writeManifest(shellProcess("first", "echo $$ > " + pid_file + "; exec sleep 30") +
                                      "  - name: missing\n    command: [/nonexistent/lcdr-thing]\n");
  std::string out;
  EXPECT_EQ(run({m}, &out), 1) << out;
  EXPECT_TRUE(contains(out, "lcdr-launch: cannot start 'missing': /nonexistent/lcdr-thing: No such file or directory"))
      << out;
  std::ifstream in(pid_file);
  pid_t first = -1;
  if (in >> first) {   // if it got as far as writing its pid
    EXPECT_FALSE(alive(first));
  }
}

}  // namespace
}  // namespace lcdr
