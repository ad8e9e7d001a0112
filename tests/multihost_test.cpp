// Three hosts on one LAN, as Linux network namespaces on this machine (docs/multihost.md): a
// `lan` namespace holds a bridge; `robot`, `control` and `supervisor` each have one veth (eth0)
// on it, addresses 10.77.K.1..3 (inside the namespaces only), multicast on, a 224.0.0.0/4 route
// on eth0, and a host name of their own (unshare --uts), so HEARTBEAT.host tells them apart.
// Nothing is added to this machine's own namespace; everything is removed in TearDown, pass or
// fail (the processes first, then the namespaces).
//
// It runs, with LCM udpm ttl=1 across the veths (a group and port of this test's own):
//   - the elastic circle on one host (deploy/sim.yaml, slot 94, DDS domain 194) as the reference;
//   - the same with the sim on robot (deploy/robot-sim.yaml) and the chain on control
//     (deploy/control.yaml), the circle sent over DDS from supervisor (lcdr-dds-supervisor, a
//     dds:-only config), recorded by lcm-logger on control: the SIM_TRUTH figures within 1.5x
//     of the reference's;
//   - again with 2 % random loss on robot's eth0 (iptables statistic): no slack cable, the
//     mission completes, the losses counted per channel;
//   - lcdr-launch --status from control: every host's processes, no conflict, no silent host;
//   - the start-up checks: ttl=0 across hosts and a missing multicast route are refused with
//     the fix named;
//   - a SIGSTOP of the estimator on control: reported by control's launcher, not by robot's.
// Skipped (with the reason) without root, ip netns, veth/bridge, unshare or iptables statistic.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/runlog/analysis.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

using namespace std::chrono_literals;
using testing::binary;
using testing::ChildProcess;

const std::string kDeploy = LCDR_DEPLOY_DIR;
const std::string kSource = LCDR_SOURCE_DIR;
constexpr int kSlot = 94;            // the single-host reference run's LCM port (tests/CMakeLists.txt)
constexpr int kDomainSingle = 194;   // DDS domains of this test
constexpr int kDomainMulti = 195;

int sh(const std::string& script, std::string* out = nullptr) {
  std::string ignored;
  return testing::runCommand({"/bin/sh", "-c", script + " 2>&1"}, out ? out : &ignored, 30s);
}

// "'NAME' (pid N) is STATE" in a launcher's log.
bool waitForState(const ChildProcess& p, const std::string& name, const std::string& state,
                  std::chrono::milliseconds timeout) {
  const std::regex re("'" + name + "' \\(pid [0-9]+\\) is " + state);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const std::string log = p.log();
    if (std::regex_search(log, re)) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
}

bool waitForText(const ChildProcess& p, const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (p.log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return p.log().find(text) != std::string::npos;
}

// The circle's figures from a recording (SIM_TRUTH against the controller's desired path), and
// the losses per channel, printed.
runlog::Analysis analyse(const std::string& log, const std::string& label) {
  runlog::Analysis a = runlog::analyzeLog(log);
  std::printf("%s: rms_error %.2f um, max_error %.2f um, min_tension %.2f N, steps %d (incomplete %d), lost %lld\n",
              label.c_str(), a.metrics.rms_error_m * 1e6, a.metrics.max_error_m * 1e6, a.metrics.min_tension_n,
              a.metrics.steps, a.metrics.incomplete_steps, static_cast<long long>(a.metrics.lost_messages));
  for (const auto& c : a.channels)
    std::printf("  %-20s messages %8lld lost %6lld\n", c.channel.c_str(), static_cast<long long>(c.messages),
                static_cast<long long>(c.lost));
  for (const auto& n : a.notes) std::printf("  note: %s\n", n.c_str());
  return a;
}

std::int64_t lostOn(const runlog::Analysis& a, const std::string& channel) {
  for (const auto& c : a.channels)
    if (c.channel == channel) return c.lost;
  return -1;
}

class MultiHost : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root (ip netns, veth, bridge, iptables)";
    std::string out;
    for (const char* tool : {"ip", "unshare", "iptables"})
      if (sh(std::string("command -v ") + tool, &out) != 0) GTEST_SKIP() << tool << " is not installed";
    sh("command -v ip", &ip_);
    ip_ = ip_.substr(0, ip_.find('\n'));
    // The chain runs from the wall clock: on a loaded machine a starved estimator makes the
    // controller latch HOLD. Under SCHED_FIFO where allowed (as the HIL test does), else as is.
    if (sh("chrt -f 10 true") == 0) {
      sh("command -v chrt", &chrt_);
      chrt_ = chrt_.substr(0, chrt_.find('\n'));
    }
    std::printf("ip: %s, real-time: %s\n", ip_.c_str(), chrt_.empty() ? "not permitted" : "chrt -f 10");
    const int id = static_cast<int>(::getpid() % 100000);
    prefix_ = "lcdrmh" + std::to_string(id);
    subnet_ = 1 + id % 250;
    group_ = "239.255.77." + std::to_string(1 + id % 250);
    url_ = "udpm://" + group_ + ":7795?ttl=1";
    if (sh("ip netns add " + ns("lan"), &out) != 0) GTEST_SKIP() << "ip netns add is not permitted here: " << out;
    created_.push_back(ns("lan"));
    std::string script = "set -e; ip -n " + ns("lan") + " link add br0 type bridge; ip -n " + ns("lan") +
                         " link set br0 up; ip -n " + ns("lan") + " link set lo up\n";
    int host = 1;
    for (const std::string role : {"robot", "control", "supervisor"}) {
      const std::string n = ns(role), v = "mh" + std::to_string(id) + role[0];
      script += "ip netns add " + n + "\n";
      script += "ip link add " + v + " netns " + n + " type veth peer name " + v + "b netns " + ns("lan") + "\n";
      script += "ip -n " + ns("lan") + " link set " + v + "b master br0 up\n";
      script += "ip -n " + n + " link set " + v + " name eth0\n";
      script += "ip -n " + n + " addr add " + address(host) + "/24 dev eth0\n";
      script += "ip -n " + n + " link set eth0 multicast on up\n";
      script += "ip -n " + n + " link set lo multicast on up\n";
      if (role != "supervisor") script += "ip -n " + n + " route add 224.0.0.0/4 dev eth0\n";
      ++host;
    }
    const int code = sh(script, &out);
    for (const std::string role : {"robot", "control", "supervisor"})
      if (sh("ip netns list | grep -qw " + ns(role)) == 0) created_.push_back(ns(role));
    if (code != 0) GTEST_SKIP() << "the kernel refused the namespaces, veths or bridge: " << out;
    if (sh("ip netns exec " + ns("robot") + " iptables -A INPUT -i eth0 -m statistic --mode random --probability 0 -j DROP"
           " && ip netns exec " + ns("robot") + " iptables -F", &out) != 0)
      GTEST_SKIP() << "iptables -m statistic does not work here: " << out;
    if (sh("ip netns exec " + ns("control") + " ping -c 1 -W 2 " + address(1), &out) != 0)
      std::printf("(ping from control to robot failed, no ping here? %s)\n", out.c_str());

    std::ofstream(dir_.path() + "/deployment.yaml")
        << "lcm_url: \"" << url_ << "\"\ncable_model: elastic\nhosts:\n"
        << "  - {role: robot, hostname: robot, interface: eth0, address: " << address(1) << "}\n"
        << "  - {role: control, hostname: control, interface: eth0, address: " << address(2) << "}\n"
        << "  - {role: supervisor, hostname: supervisor, interface: eth0, address: " << address(3)
        << ", lcm: false}\n";
  }

  void TearDown() override {
    children_.clear();   // every process, by pid (ChildProcess: SIGTERM, then SIGKILL)
    for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
      std::string out;
      if (sh("ip netns pids " + *it + " | xargs -r kill -9; ip netns del " + *it, &out) != 0)
        ADD_FAILURE() << "could not remove namespace " << *it << ": " << out;
    }
    std::string left;
    sh("ip netns list | grep " + prefix_ + " || true", &left);
    EXPECT_TRUE(left.empty()) << "namespaces left: " << left;
  }

  std::string ns(const std::string& role) const { return prefix_ + "-" + role; }
  std::string address(int host) const { return "10.77." + std::to_string(subnet_) + "." + std::to_string(host); }
  std::string deploymentFile() const { return dir_.path() + "/deployment.yaml"; }

  // argv run inside namespace `role`, with the host name `role`.
  std::vector<std::string> inHost(const std::string& role, const std::vector<std::string>& argv) const {
    std::vector<std::string> out = {ip_, "netns", "exec", ns(role), "unshare", "--uts", "/bin/sh", "-c",
                                    "hostname \"$0\" && exec \"$@\"", role};
    out.insert(out.end(), argv.begin(), argv.end());
    return out;
  }

  // argv under SCHED_FIFO `priority` where permitted (the launcher's children inherit it).
  std::vector<std::string> realtime(std::vector<std::string> argv, int priority = 10) const {
    if (!chrt_.empty()) argv.insert(argv.begin(), {chrt_, "-f", std::to_string(priority)});
    return argv;
  }

  ChildProcess& start(const std::string& name, const std::vector<std::string>& argv) {
    children_.push_back(std::make_unique<ChildProcess>(argv, dir_.path() + "/" + name + ".log"));
    return *children_.back();
  }

  // lcdr-dds-supervisor in `role` (or on this host if role is ""), returns its exit code.
  int ddsSupervisor(const std::string& role, int domain, const std::vector<std::string>& args, std::string* out) {
    std::vector<std::string> argv = {binary("lcdr-dds-supervisor"), "--config", kSource + "/config/dds-supervisor.yaml",
                                     "--domain", std::to_string(domain)};
    if (!role.empty()) {
      argv.insert(argv.end(), {"--interfaces", "127.0.0.1," + address(3), "--peers", address(2)});
      argv = inHost(role, argv);
    }
    argv.insert(argv.end(), args.begin(), args.end());
    const int code = testing::runCommand(argv, out, 60s);
    std::printf("lcdr-dds-supervisor %s -> %d:\n%s", args[0].c_str(), code, out->c_str());
    return code;
  }

  // The circle over DDS, then a watch until it has completed. Returns true if it completed.
  bool circle(const std::string& role, int domain) {
    std::string out;
    // A late estimate while the chain starts (or after the previous phase) latches HOLD; TRACK
    // resumes it, through the bridge's mode command (what an operator does).
    EXPECT_EQ(ddsSupervisor(role, domain, {"mode", "TRACK", "--timeout", "10"}, &out), 0) << out;
    EXPECT_EQ(ddsSupervisor(role, domain, {"circle", "--timeout", "20"}, &out), 0) << out;
    EXPECT_NE(out.find("result=ACCEPTED"), std::string::npos) << out;
    // The paper's circle takes 5 s; the last state seen after 7 s shows the planner's status.
    ddsSupervisor(role, domain, {"watch", "--duration", "7"}, &out);
    // Completed (STATUS_COMPLETED) and still tracking (not latched in HOLD on a stale estimate).
    return out.find("planner_status=4") != std::string::npos && out.find(" mode=TRACK ") != std::string::npos;
  }

  // The circle recorded by lcm-logger (in namespace `ns_name`, or on this host if ""), into
  // NAME.lcmlog. A circle that ends in HOLD (the controller latches it on one estimate later than
  // rates.estimate_stale_ms: a starved process on a loaded machine, deploy/README "Timing") is
  // said and run once more, into a new recording; false if the second one fails too.
  bool recordedCircle(const std::string& name, const std::string& role, int domain, const std::string& ns_name,
                      const std::string& url, std::string* log_path) {
    for (int attempt = 1; attempt <= 2; ++attempt) {
      *log_path = dir_.path() + "/" + name + "_" + std::to_string(attempt) + ".lcmlog";
      std::vector<std::string> argv = {logger(), "--lcm-url=" + url + "&recv_buf_size=8388608", *log_path};
      if (!ns_name.empty()) argv.insert(argv.begin(), {ip_, "netns", "exec", ns_name});
      // At the chain's priority: below it the recorder is starved (recorder.h), above it the
      // recorder's bursts delay the estimator past rates.estimate_stale_ms.
      ChildProcess rec(realtime(argv), dir_.path() + "/" + name + "_logger.log");
      std::this_thread::sleep_for(500ms);
      bool ok = circle(role, domain);
      rec.stop(5s);
      if (ok) {
        // The platform followed: within a tenth of the paper circle's 0.1 m radius all along
        // (a run whose actuators stayed braked after a HOLD leaves it at the start).
        const runlog::Analysis a = runlog::analyzeLog(*log_path);
        ok = a.metrics.steps > 0 && a.metrics.max_error_m < 0.01;
        if (!ok) std::printf("%s: attempt %d: the platform did not follow the circle (max error %.4f m)\n", name.c_str(),
                             attempt, a.metrics.max_error_m);
      }
      if (ok) return true;
      std::printf("%s: attempt %d did not complete in TRACK (the controller latched HOLD or the mission did not "
                  "finish)%s\n", name.c_str(), attempt, attempt == 1 ? "; once more" : "");
    }
    return false;
  }

  std::string logger() const { return LCDR_LCM_LOGGER; }
  void scenario(bool with_loss);

  testing::TempDir dir_;
  std::string prefix_, group_, url_, ip_, chrt_;
  int subnet_ = 0;
  std::vector<std::string> created_;
  std::vector<std::unique_ptr<ChildProcess>> children_;
};

// Everything but the loss, or (with_loss) only the deployment and the circle under 2 % loss.
void MultiHost::scenario(bool with_loss) {
  // ---- The reference: everything on this host.
  double single_rms = 0.0;
  if (!with_loss) {
    const std::string url = testing::privateLcmUrl(kSlot);
    ChildProcess& launch = start("single", realtime({binary("lcdr-launch"), kDeploy + "/sim.yaml", "--lcm-url", url,
                                                     "--set", "SIM_MODE=realtime", "--set", "LOOP_POLICY=fifo",
                                                     "--set", "CABLE_MODEL=elastic",
                                                     "--set", "DDS_DOMAIN=" + std::to_string(kDomainSingle)}));
    ASSERT_TRUE(waitForState(launch, "controller", "RUNNING", 20s)) << launch.log();
    ASSERT_TRUE(waitForState(launch, "estimator", "RUNNING", 20s)) << launch.log();
    std::this_thread::sleep_for(1s);
    std::string log;
    ASSERT_TRUE(recordedCircle("single", "", kDomainSingle, "", url.substr(0, url.find('?')) + "?ttl=0", &log))
        << launch.log();
    EXPECT_EQ(launch.stop(10s), 0) << launch.log();
    single_rms = analyse(log, "one host").metrics.rms_error_m;
    ASSERT_GT(single_rms, 0.0);
    children_.clear();
  }

  // ---- The start-up checks, before anything runs across the hosts.
  if (!with_loss) {
    std::string out;
    const int ttl0 = testing::runCommand(
        inHost("control", {"/bin/sh", "-c", "exec \"$@\" 2>&1", "sh", binary("lcdr-launch"), kDeploy + "/control.yaml",
                           "--set", "DEPLOYMENT=" + deploymentFile(), "--lcm-url", "udpm://" + group_ + ":7795?ttl=0"}),
        &out, 20s);
    std::printf("ttl=0 across hosts -> %d: %s", ttl0, out.c_str());
    EXPECT_EQ(ttl0, 2);
    EXPECT_NE(out.find("has ttl=0: its messages never leave this host, but the deployment has 2 hosts; set ttl=1"),
              std::string::npos) << out;
    EXPECT_NE(out.find("nothing was started"), std::string::npos) << out;
    // No route on the supervisor namespace: the robot manifest there is refused, the fix named.
    std::ofstream(dir_.path() + "/noroute.yaml")
        << "lcm_url: \"" << url_ << "\"\nhosts:\n"
        << "  - {role: robot, hostname: supervisor, interface: eth0, address: " << address(3) << "}\n"
        << "  - {role: control, hostname: control, interface: eth0, address: " << address(2) << "}\n";
    std::string route_out;
    const int noroute = testing::runCommand(
        inHost("supervisor", {"/bin/sh", "-c", "exec \"$@\" 2>&1", "sh", binary("lcdr-launch"),
                              kDeploy + "/robot-sim.yaml", "--set", "DEPLOYMENT=" + dir_.path() + "/noroute.yaml"}),
        &route_out, 20s);
    std::printf("no multicast route -> %d: %s", noroute, route_out.c_str());
    EXPECT_EQ(noroute, 2);
    EXPECT_NE(route_out.find("multicast cannot leave this host: no route to the LCM group " + group_),
              std::string::npos) << route_out;
    EXPECT_NE(route_out.find("ip route add 224.0.0.0/4 dev eth0"), std::string::npos) << route_out;
  }

  // ---- The sim on robot, the chain on control.
  const std::vector<std::string> sets = {"--set", "DEPLOYMENT=" + deploymentFile(), "--set",
                                         "DDS_DOMAIN=" + std::to_string(kDomainMulti)};
  std::vector<std::string> robot_argv = {binary("lcdr-launch"), kDeploy + "/robot-sim.yaml"};
  robot_argv.insert(robot_argv.end(), sets.begin(), sets.end());
  std::vector<std::string> control_argv = {binary("lcdr-launch"), kDeploy + "/control.yaml"};
  control_argv.insert(control_argv.end(), sets.begin(), sets.end());
  ChildProcess& robot = start("robot", realtime(inHost("robot", robot_argv)));
  ChildProcess& control = start("control", realtime(inHost("control", control_argv)));
  ASSERT_TRUE(waitForState(robot, "sim", "RUNNING", 20s)) << robot.log();
  // The estimator runs on CABLE_STATE from the robot host: RUNNING means LCM crosses the LAN.
  ASSERT_TRUE(waitForState(control, "estimator", "RUNNING", 20s)) << control.log() << robot.log();
  ASSERT_TRUE(waitForState(control, "controller", "RUNNING", 20s)) << control.log();
  std::this_thread::sleep_for(1s);

  // --status from the control host: both hosts' processes, no conflict, no silent host.
  if (!with_loss) {
    std::string status;
    EXPECT_EQ(testing::runCommand(inHost("control", {binary("lcdr-launch"), "--status", "--deployment",
                                                     deploymentFile(), "--listen", "1.5"}),
                                  &status, 20s),
              0);
    std::printf("%s", status.c_str());
    EXPECT_TRUE(std::regex_search(status, std::regex("\\nrobot +sim ")) ) << status;
    EXPECT_TRUE(std::regex_search(status, std::regex("\\ncontrol +estimator ")) ) << status;
    EXPECT_EQ(status.find("conflict"), std::string::npos) << status;
    EXPECT_EQ(status.find("is silent"), std::string::npos) << status;
  }

  if (!with_loss) {
    std::string log;
    EXPECT_TRUE(recordedCircle("multi", "supervisor", kDomainMulti, ns("control"), url_, &log)) << control.log();
    const runlog::Analysis a = analyse(log, "robot + control");
    ASSERT_GT(a.metrics.steps, 0);
    std::printf("rms error: one host %.2f um, two hosts %.2f um (ratio %.2f)\n", single_rms * 1e6,
                a.metrics.rms_error_m * 1e6, a.metrics.rms_error_m / single_rms);
    EXPECT_LE(a.metrics.rms_error_m, 1.5 * single_rms);
  }

  // ---- 2 % random loss on the robot host's LAN interface, both directions.
  if (with_loss) {
    std::string out;
    ASSERT_EQ(sh("ip netns exec " + ns("robot") +
                     " iptables -A INPUT -i eth0 -m statistic --mode random --probability 0.02 -j DROP && "
                     "ip netns exec " + ns("robot") +
                     " iptables -A OUTPUT -o eth0 -m statistic --mode random --probability 0.02 -j DROP",
                 &out),
              0)
        << out;
    std::string log;
    EXPECT_TRUE(recordedCircle("lossy", "supervisor", kDomainMulti, ns("control"), url_, &log))
        << "the mission did not complete in TRACK with 2 % loss\n" << control.log();
    sh("ip netns exec " + ns("robot") + " iptables -L -v -n", &out);
    std::printf("robot's iptables:\n%s", out.c_str());
    const runlog::Analysis a = analyse(log, "robot + control, 2 % loss");
    EXPECT_GT(a.metrics.min_tension_n, 0.0) << "a slack cable";
    EXPECT_GT(lostOn(a, "CABLE_STATE"), 0) << "the losses of the robot's channels are counted";
    EXPECT_GT(lostOn(a, "SIM_TRUTH"), 0);
    std::printf("lost on the robot's channels: CABLE_STATE %lld, SIM_TRUTH %lld; on control's own: POSE_ESTIMATE %lld\n",
                static_cast<long long>(lostOn(a, "CABLE_STATE")), static_cast<long long>(lostOn(a, "SIM_TRUTH")),
                static_cast<long long>(lostOn(a, "POSE_ESTIMATE")));
    sh("ip netns exec " + ns("robot") + " iptables -F", &out);
  }

  // ---- The estimator on control stops (SIGSTOP): control's launcher reports it, robot's does not.
  if (!with_loss) {
    std::smatch m;
    const std::string log = control.log();
    ASSERT_TRUE(std::regex_search(log, m, std::regex("estimator \\(pid ([0-9]+)\\)"))) << log;
    const pid_t estimator = static_cast<pid_t>(std::stol(m[1]));
    ASSERT_EQ(::kill(estimator, SIGSTOP), 0);
    EXPECT_TRUE(waitForText(control, "'estimator' (pid " + std::to_string(estimator) + ") stopped heart-beating", 10s))
        << control.log();
    ::kill(estimator, SIGCONT);
    EXPECT_EQ(robot.log().find("estimator"), std::string::npos) << robot.log();
    EXPECT_EQ(robot.log().find("stopped heart-beating"), std::string::npos) << robot.log();
  }
  EXPECT_EQ(control.stop(10s), 0) << control.log();
  EXPECT_EQ(robot.stop(10s), 0) << robot.log();
  std::printf("control's launcher:\n%s\nrobot's launcher:\n%s", control.log().c_str(), robot.log().c_str());

  if (with_loss) return;
  // ---- Without multicast: LCM's TCP hub on control, tcpq:// for the control host's processes;
  // --status from the supervisor namespace, which has no multicast route. (Monitoring and tools
  // only: the 1 kHz loop does not keep up through the hub, docs/multihost.md.)
  if (std::string(LCDR_JAVA).empty() || std::string(LCDR_LCM_JAR).empty()) {
    std::printf("(no java or lcm.jar: the tcpq:// part is left out)\n");
    return;
  }
  const std::string tcpq = "tcpq://" + address(2) + ":7797";
  start("hub", {ip_, "netns", "exec", ns("control"), LCDR_JAVA, "-cp", LCDR_LCM_JAR, "lcm.lcm.TCPService", "7797"});
  std::this_thread::sleep_for(1500ms);   // the JVM starts
  control_argv.insert(control_argv.end(), {"--lcm-url", tcpq});
  ChildProcess& control_tcp = start("control_tcp", inHost("control", control_argv));
  EXPECT_TRUE(waitForText(control_tcp, "started 4 processes", 20s)) << control_tcp.log();
  std::this_thread::sleep_for(2s);   // their first HEARTBEATs through the hub
  std::string status;
  testing::runCommand(inHost("supervisor", {binary("lcdr-launch"), "--status", "--lcm-url", tcpq, "--listen", "1.5"}),
                      &status, 20s);
  std::printf("over tcpq:\n%s", status.c_str());
  EXPECT_TRUE(std::regex_search(status, std::regex("\\ncontrol +controller "))) << status;
  EXPECT_TRUE(std::regex_search(status, std::regex("\\ncontrol +planner "))) << status;
  EXPECT_EQ(control_tcp.stop(10s), 0) << control_tcp.log();
}

TEST_F(MultiHost, CircleAcrossHostsStatusChecksTcpqAndAStoppedEstimator) { scenario(false); }

TEST_F(MultiHost, TwoPercentLossBetweenRobotAndControl) { scenario(true); }

// No namespaces needed: the supervisor's exit codes are in --help, it reads a dds:-only file,
// and it says "no bridge matched" when discovery finds none (DDS domain 196: nobody's).
TEST(DdsSupervisor, ExitCodesInHelpDdsOnlyConfigAndNoBridgeMatched) {
  std::string help;
  EXPECT_EQ(testing::runCommand({binary("lcdr-dds-supervisor"), "--help"}, &help, 10s), 0);
  EXPECT_NE(help.find("Exit codes:"), std::string::npos) << help;
  for (const char* code : {"\n  0  ", "\n  1  ", "\n  2  ", "\n  3  ", "\n  4  "})
    EXPECT_NE(help.find(code), std::string::npos) << code << "\n" << help;
  std::string out;
  const int code = testing::runCommand({binary("lcdr-dds-supervisor"), "--config", kSource + "/config/dds-supervisor.yaml",
                                        "--domain", "196", "watch", "--match-timeout", "1", "--duration", "0.3"},
                                       &out, 20s);
  std::printf("%s", out.c_str());
  EXPECT_EQ(code, 3);
  EXPECT_NE(out.find("no bridge matched within 1.0 s (domain 196, interfaces 127.0.0.1, peers 127.0.0.1)"),
            std::string::npos) << out;
}

}  // namespace
}  // namespace lcdr
