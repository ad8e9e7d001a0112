// The Supervisor in this process, with small /bin/sh children: output prefixing, exit
// reports and endings, start failures, and stopping (SIGTERM, SIGKILL after the grace
// period, whole process groups). The output goes to a file the test reads.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/launch/supervisor.h"
#include "lcdr/testing/process.h"

namespace lcdr::launch {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

bool alive(pid_t pid) { return testing::processAlive(pid); }

ProcessSpec shell(const std::string& name, const std::string& script, bool required = true) {
  return ProcessSpec{name, {"/bin/sh", "-c", script}, {}, required, {}, {}, {}, {}};
}

class SupervisorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { becomeChildSubreaper(); }   // orphans come back to be reaped

  SupervisorTest() : path_(dir_.path() + "/out.log") {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  }
  ~SupervisorTest() override { ::close(fd_); }

  SupervisorOptions options(std::chrono::milliseconds grace = 2000ms) const { return SupervisorOptions{grace, fd_}; }

  std::string output() const {
    std::ifstream in(path_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  // Polls until `done()` or `timeout`; returns done().
  static bool pollUntil(Supervisor& s, const std::function<bool()>& done, std::chrono::milliseconds timeout = 5000ms) {
    const auto deadline = Clock::now() + timeout;
    while (!done() && Clock::now() < deadline) s.poll(20ms);
    return done();
  }

  // The pid a child printed as "[name] pid=N".
  pid_t printedPid(const std::string& name) const {
    std::smatch m;
    const std::string out = output();
    if (!std::regex_search(out, m, std::regex("\\[" + name + "\\] pid=([0-9]+)"))) return -1;
    return static_cast<pid_t>(std::stol(m[1]));
  }

  testing::TempDir dir_;
  std::string path_;
  int fd_ = -1;
};

TEST_F(SupervisorTest, PrefixesLinesOfStdoutAndStderrAndFlushesAPartialLastLine) {
  Supervisor s({shell("a", "echo one; echo two >&2; printf 'three\\nno newline'")}, options());
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return s.ending() != Ending::kRunning; }));
  EXPECT_FALSE(s.poll(0ms));
  const std::string out = output();
  EXPECT_NE(out.find("[a] one\n[a] two\n[a] three\n[a] no newline\n"), std::string::npos) << out;
  const pid_t pid = s.processes()[0].pid;
  EXPECT_NE(out.find("lcdr-launch: required process 'a' (pid " + std::to_string(pid) +
                     ") exited with code 0 (finished); stopping the deployment"),
            std::string::npos)
      << out;
  EXPECT_EQ(s.ending(), Ending::kRequiredFinished);
  EXPECT_EQ(s.exitCode(), 0);
  // The last words come before the report.
  EXPECT_LT(out.find("[a] no newline"), out.find("required process 'a'"));
}

TEST_F(SupervisorTest, ChildrenGetTheEnvironmentOverridesAndNoStdin) {
  ::setenv("LCDR_LAUNCH_TEST_INHERITED", "inherited", 1);
  Supervisor s({ProcessSpec{"env",
                            {"/bin/sh", "-c", "echo \"$LCM_DEFAULT_URL $EXTRA $LCDR_LAUNCH_TEST_INHERITED\"; cat"},
                            {"LCM_DEFAULT_URL=memq://", "EXTRA=extra"},
                            true,
                            {},
                            {},
                            {},
                            {}}},
               options());
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return s.ending() != Ending::kRunning; }));   // cat reads /dev/null: EOF
  EXPECT_NE(output().find("[env] memq:// extra inherited\n"), std::string::npos) << output();
  EXPECT_EQ(s.exitCode(), 0);
  ::unsetenv("LCDR_LAUNCH_TEST_INHERITED");
}

TEST_F(SupervisorTest, StartedLineNamesEveryPid) {
  Supervisor s({shell("a", "exec sleep 30"), shell("b", "exec sleep 30")}, options());
  s.start();
  const auto p = s.processes();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_TRUE(p[0].running);
  EXPECT_EQ(s.startedLine(),
            "a (pid " + std::to_string(p[0].pid) + "), b (pid " + std::to_string(p[1].pid) + ")");
  // Each child leads its own process group.
  EXPECT_EQ(::getpgid(p[0].pid), p[0].pid);
  EXPECT_EQ(::getpgid(p[1].pid), p[1].pid);
  s.stop("test over");
  EXPECT_EQ(s.ending(), Ending::kStopRequested);
  EXPECT_EQ(s.exitCode(), 0);
  EXPECT_FALSE(alive(p[0].pid));
  EXPECT_FALSE(alive(p[1].pid));
  const std::string out = output();
  EXPECT_NE(out.find("lcdr-launch: test over; stopping the deployment"), std::string::npos) << out;
  EXPECT_NE(out.find("'a' (pid " + std::to_string(p[0].pid) + ") was killed by SIGTERM"), std::string::npos) << out;
  EXPECT_NE(out.find("lcdr-launch: all processes stopped; exit code 0 (test over)"), std::string::npos) << out;
}

TEST_F(SupervisorTest, RequiredFailureEndsTheDeploymentWithExitCode1) {
  Supervisor s({shell("stays", "exec sleep 30"), shell("dies", "echo bye; kill -KILL $$")}, options());
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return s.ending() != Ending::kRunning; }));
  EXPECT_EQ(s.ending(), Ending::kRequiredFailed);
  EXPECT_EQ(s.exitCode(), 1);
  const pid_t dead = s.processes()[1].pid;
  EXPECT_EQ(s.endingReason(), "required process 'dies' (pid " + std::to_string(dead) + ") was killed by SIGKILL");
  EXPECT_TRUE(s.processes()[0].running);   // the caller decides when to stop
  s.stop();
  EXPECT_FALSE(alive(s.processes()[0].pid));
  EXPECT_EQ(s.exitCode(), 1);   // stopping does not change why it ended
  EXPECT_NE(output().find("[dies] bye\n"), std::string::npos);
}

TEST_F(SupervisorTest, NonRequiredExitIsReportedAndTheOthersKeepRunning) {
  Supervisor s({shell("main", "exec sleep 30"), shell("helper", "exit 4", /*required=*/false)}, options());
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return !s.processes()[1].running; }));
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(s.poll(20ms));
  EXPECT_EQ(s.ending(), Ending::kRunning);
  EXPECT_TRUE(alive(s.processes()[0].pid));
  ASSERT_TRUE(s.processes()[1].exit.has_value());
  EXPECT_EQ(s.processes()[1].exit->code(), 4);
  EXPECT_NE(output().find("lcdr-launch: process 'helper' (pid " + std::to_string(s.processes()[1].pid) +
                          ") exited with code 4; it is not required, the others keep running"),
            std::string::npos)
      << output();
  s.stop();
  EXPECT_EQ(s.exitCode(), 0);
}

TEST_F(SupervisorTest, OnlyNonRequiredProcessesEndWhenAllHaveExited) {
  Supervisor s({shell("a", "exit 0", false), shell("b", "sleep 0.1; exit 2", false)}, options());
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return s.ending() != Ending::kRunning; }));
  EXPECT_EQ(s.ending(), Ending::kAllExited);
  EXPECT_EQ(s.exitCode(), 1);   // b failed
}

TEST_F(SupervisorTest, StopEscalatesToSigkillAfterTheGracePeriod) {
  Supervisor s({shell("stubborn", "trap '' TERM; echo pid=$$; while :; do sleep 0.05; done")}, options(200ms));
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return printedPid("stubborn") > 0; }));
  const auto t0 = Clock::now();
  s.stop();
  const auto took = Clock::now() - t0;
  EXPECT_GE(took, 200ms);
  EXPECT_LT(took, 2000ms);
  const auto p = s.processes()[0];
  ASSERT_TRUE(p.exit.has_value());
  EXPECT_TRUE(p.exit->signaled());
  EXPECT_EQ(p.exit->signal(), SIGKILL);
  EXPECT_FALSE(alive(p.pid));
  EXPECT_NE(output().find("'stubborn' (pid " + std::to_string(p.pid) + ") did not stop within 200 ms; sending SIGKILL"),
            std::string::npos)
      << output();
}

TEST_F(SupervisorTest, StopTakesTheWholeProcessGroup) {
  // The shell's background child is in the shell's process group; it must go too.
  Supervisor s({shell("parent", "sleep 30 & echo pid=$!; wait")}, options());
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return printedPid("parent") > 0; }));
  const pid_t grandchild = printedPid("parent");
  ASSERT_TRUE(alive(grandchild));
  s.stop();
  EXPECT_FALSE(alive(grandchild));
}

TEST_F(SupervisorTest, AnExitedChildsLeftoversAreStopped) {
  Supervisor s({shell("main", "exec sleep 30"),
                shell("forker", "sleep 30 & echo pid=$!; exit 0", /*required=*/false)},
               options());
  s.start();
  ASSERT_TRUE(pollUntil(s, [&] { return !s.processes()[1].running && printedPid("forker") > 0; }));
  const pid_t orphan = printedPid("forker");
  const auto deadline = Clock::now() + 2s;
  while (alive(orphan) && Clock::now() < deadline) s.poll(20ms);
  EXPECT_FALSE(alive(orphan));
  EXPECT_TRUE(alive(s.processes()[0].pid));
}

TEST_F(SupervisorTest, StartFailureNamesTheProgramAndStopsTheOthers) {
  Supervisor s({shell("first", "exec sleep 30"), ProcessSpec{"bad", {"/nonexistent/program"}, {}, true, {}, {}, {}, {}}}, options());
  try {
    s.start();
    FAIL() << "no LaunchError";
  } catch (const LaunchError& e) {
    EXPECT_STREQ(e.what(), "cannot start 'bad': /nonexistent/program: No such file or directory");
  }
  EXPECT_EQ(s.ending(), Ending::kStartFailed);
  EXPECT_EQ(s.exitCode(), 1);
  EXPECT_FALSE(s.processes()[0].running);
  EXPECT_FALSE(alive(s.processes()[0].pid));
}

TEST_F(SupervisorTest, BareProgramNotFoundInPath) {
  Supervisor s({ProcessSpec{"bare", {"no-such-program"}, {}, true, {}, {}, {}, {}}}, options());
  try {
    s.start();
    FAIL() << "no LaunchError";
  } catch (const LaunchError& e) {
    EXPECT_STREQ(e.what(), "cannot start 'bare': program 'no-such-program' was not found in PATH");
  }
}

TEST_F(SupervisorTest, NothingIsLeftWhenTheSupervisorIsDestroyed) {
  pid_t pid = -1;
  {
    Supervisor s({shell("a", "exec sleep 30")}, options());
    s.start();
    pid = s.processes()[0].pid;
    ASSERT_TRUE(alive(pid));
  }
  EXPECT_FALSE(alive(pid));
}

TEST(ExitStatus, Describes) {
  EXPECT_EQ((ExitStatus{0}).describe(), "exited with code 0");
  EXPECT_TRUE((ExitStatus{0}).success());
  EXPECT_EQ((ExitStatus{3 << 8}).describe(), "exited with code 3");
  EXPECT_FALSE((ExitStatus{3 << 8}).success());
  EXPECT_EQ((ExitStatus{SIGTERM}).describe(), "was killed by SIGTERM");
  EXPECT_EQ((ExitStatus{SIGSEGV | 0x80}).describe(), "was killed by SIGSEGV (core dumped)");
  EXPECT_EQ(signalName(SIGKILL), "SIGKILL");
  EXPECT_EQ(signalName(99), "signal 99");
}

// Runs the supervisor until `done()` or `timeout`; returns false on timeout.
bool runUntil(Supervisor& s, const std::function<bool()>& done, std::chrono::milliseconds timeout,
              const std::function<void()>& each = {}) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (each) each();
    const bool running = s.poll(10ms);
    if (done()) return true;
    if (!running) return done();
  }
  return false;
}

TEST(RestartDelay, DoublesUpToTheCap) {
  RestartSpec r;
  r.backoff = 500ms;
  r.max_backoff = 3000ms;
  EXPECT_EQ(restartDelay(r, 1), 500ms);
  EXPECT_EQ(restartDelay(r, 2), 1000ms);
  EXPECT_EQ(restartDelay(r, 3), 2000ms);
  EXPECT_EQ(restartDelay(r, 4), 3000ms);
  EXPECT_EQ(restartDelay(r, 40), 3000ms);
}

TEST_F(SupervisorTest, OnFailureRestartsWithBackOffUpToTheLimit) {
  ProcessSpec failing = shell("flaky", "echo run; exit 3");
  failing.restart.on_failure = true;
  failing.restart.limit = 2;
  failing.restart.backoff = 50ms;
  Supervisor s({failing, shell("steady", "exec sleep 30")}, options());
  s.start();
  const auto t0 = Clock::now();
  EXPECT_TRUE(runUntil(s, [&] { return s.ending() != Ending::kRunning; }, 5000ms)) << output();
  const auto took = Clock::now() - t0;
  s.stop();
  const std::string out = output();
  // Three runs: the first and two restarts, 50 ms then 100 ms apart; then the limit.
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n') > 0, true);
  std::size_t runs = 0;
  for (std::size_t p = out.find("[flaky] run"); p != std::string::npos; p = out.find("[flaky] run", p + 1)) ++runs;
  EXPECT_EQ(runs, 3u) << out;
  EXPECT_NE(out.find("exited with code 3; restarting it in 0.05 s (restart 1 of 2)"), std::string::npos) << out;
  EXPECT_NE(out.find("exited with code 3; restarting it in 0.10 s (restart 2 of 2)"), std::string::npos) << out;
  EXPECT_NE(out.find("restart limit (2) reached"), std::string::npos) << out;
  EXPECT_GE(took, 150ms);
  EXPECT_EQ(s.ending(), Ending::kRequiredFailed);
  EXPECT_EQ(s.exitCode(), 1);
  EXPECT_EQ(s.processes()[0].restarts, 2);
}

TEST_F(SupervisorTest, OnFailureDoesNotRestartASuccessfulExit) {
  ProcessSpec done = shell("done", "exit 0");
  done.restart.on_failure = true;
  Supervisor s({done}, options());
  s.start();
  EXPECT_TRUE(runUntil(s, [&] { return s.ending() != Ending::kRunning; }, 3000ms));
  s.stop();
  EXPECT_EQ(s.ending(), Ending::kRequiredFinished) << output();
  EXPECT_EQ(s.processes()[0].restarts, 0);
}

TEST_F(SupervisorTest, ASilentProcessIsKilledAndRestartedWhenItsPolicySaysSo) {
  ProcessSpec watched = shell("watched", "exec sleep 30");
  watched.heartbeat_timeout = 200ms;
  watched.startup_timeout = 2000ms;
  watched.restart.on_failure = true;
  watched.restart.limit = 1;
  watched.restart.backoff = 50ms;
  Supervisor s({watched}, options());
  s.start();
  const pid_t first = s.processes()[0].pid;
  // Heart-beating for 0.5 s: nothing happens.
  const auto beat_until = Clock::now() + 500ms;
  EXPECT_FALSE(runUntil(s, [&] { return s.processes()[0].pid != first; }, 500ms, [&] {
    if (Clock::now() < beat_until) s.heartbeat(HeartbeatSource{s.ownHost(), s.processes()[0].pid, "b:" + std::to_string(s.processes()[0].pid) + ":1", "watched"}, 1);
  }));
  EXPECT_EQ(s.processes()[0].heartbeat_state, 1);
  // Then silence: killed, restarted with a new pid.
  EXPECT_TRUE(runUntil(s, [&] { return s.processes()[0].pid != first && s.processes()[0].running; }, 3000ms))
      << output();
  EXPECT_FALSE(alive(first));
  const std::string out = output();
  EXPECT_NE(out.find("'watched' (pid " + std::to_string(first) + ") stopped heart-beating"), std::string::npos) << out;
  EXPECT_NE(out.find("restarted 'watched'"), std::string::npos) << out;
  // The new one does not heart-beat either and no restart is left: the deployment ends.
  EXPECT_TRUE(runUntil(s, [&] { return s.ending() != Ending::kRunning; }, 5000ms)) << output();
  EXPECT_EQ(s.ending(), Ending::kRequiredFailed);
  EXPECT_NE(output().find("sent no HEARTBEAT within 2.00 s of its start"), std::string::npos) << output();
  s.stop();
  EXPECT_EQ(s.exitCode(), 1);
}

TEST_F(SupervisorTest, ASilentRequiredProcessWithoutPolicyEndsTheDeployment) {
  ProcessSpec watched = shell("watched", "exec sleep 30");
  watched.heartbeat_timeout = 200ms;
  watched.startup_timeout = 300ms;
  Supervisor s({watched, shell("other", "exec sleep 30")}, options());
  s.start();
  const pid_t pid = s.processes()[0].pid;
  EXPECT_TRUE(runUntil(s, [&] { return s.ending() != Ending::kRunning; }, 3000ms)) << output();
  s.stop();
  EXPECT_EQ(s.ending(), Ending::kRequiredFailed);
  EXPECT_NE(output().find("required process 'watched' (pid " + std::to_string(pid) +
                          ") sent no HEARTBEAT within 0.30 s of its start; stopping the deployment"),
            std::string::npos)
      << output();
  EXPECT_FALSE(alive(pid));
  EXPECT_FALSE(alive(s.processes()[1].pid));
}

}  // namespace
}  // namespace lcdr::launch
