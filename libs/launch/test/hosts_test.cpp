// Several hosts: the deployment file, the per-host manifests, the start-up checks of the LCM URL
// and of the cable model, HEARTBEAT validation, the health table across hosts (conflicts, silent
// hosts) and the supervisor's matching of HEARTBEATs by host, pid and instance id.
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/heartbeat_t.hpp"
#include "lcdr/launch/health.h"
#include "lcdr/launch/hosts.h"
#include "lcdr/launch/manifest.h"
#include "lcdr/launch/supervisor.h"
#include "lcdr/testing/messages.h"
#include "lcdr/testing/process.h"

namespace lcdr::launch {
namespace {

using namespace std::chrono_literals;

const std::string kDeploy = LCDR_DEPLOY_DIR;

std::string errorOf(const std::string& yaml) {
  try {
    parseHostsFile(yaml, "d.yaml");
  } catch (const ManifestError& e) {
    return e.what();
  }
  return "no error";
}

const char* kTwoHosts =
    "lcm_url: \"udpm://239.255.76.67:7667?ttl=1\"\n"
    "cable_model: ideal\n"
    "hosts:\n"
    "  - {role: robot, hostname: r1, interface: eth0, address: 10.0.0.1}\n"
    "  - {role: control, hostname: c1, interface: eth1, address: 10.0.0.2}\n"
    "  - {role: supervisor, hostname: s1, interface: eth0, address: 10.0.0.3, lcm: false}\n";

TEST(HostsFile, ParsesEveryField) {
  const HostsFile f = parseHostsFile(kTwoHosts, "d.yaml");
  EXPECT_EQ(f.lcm_url, "udpm://239.255.76.67:7667?ttl=1");
  EXPECT_EQ(f.cable_model, "ideal");
  ASSERT_EQ(f.hosts.size(), 3u);
  EXPECT_EQ(f.lcmHostCount(), 2);
  EXPECT_EQ(f.find("control")->interface, "eth1");
  EXPECT_FALSE(f.find("supervisor")->lcm);
  EXPECT_EQ(f.find("nobody"), nullptr);
  const auto v = hostVariables(f, "control");
  EXPECT_EQ(v.at("HOST_ADDRESS"), "10.0.0.2");
  EXPECT_EQ(v.at("HOST_NAME"), "c1");
  EXPECT_EQ(v.at("HOST_INTERFACE"), "eth1");
  EXPECT_EQ(v.at("ADDRESS_SUPERVISOR"), "10.0.0.3");
  EXPECT_EQ(v.at("ADDRESS_ROBOT"), "10.0.0.1");
  EXPECT_EQ(v.at("CABLE_MODEL"), "ideal");
  EXPECT_THROW(hostVariables(f, "nobody"), ManifestError);
}

TEST(HostsFile, ErrorsNameFileKeyAndValue) {
  std::string e = errorOf("hosts: []\nlcm_url: udpm://239.255.76.67:7667\n");
  EXPECT_NE(e.find("d.yaml:1: hosts must be a non-empty list"), std::string::npos) << e;
  e = errorOf("lcm_url: nonsense\nhosts: [{role: robot, hostname: r, interface: eth0, address: 10.0.0.1}]\n");
  EXPECT_NE(e.find("lcm_url must be an LCM URL"), std::string::npos) << e;
  e = errorOf("lcm_url: udpm://\nhosts: [{role: Robot, hostname: r, interface: eth0, address: 10.0.0.1}]\n");
  EXPECT_NE(e.find("hosts[0].role must be [a-z][a-z0-9_]*"), std::string::npos) << e;
  e = errorOf("lcm_url: udpm://\nhosts: [{role: robot, hostname: r, interface: eth0, address: 10.0.0.300}]\n");
  EXPECT_NE(e.find("hosts[0].address must be an IPv4 address"), std::string::npos) << e;
  EXPECT_NE(e.find("10.0.0.300"), std::string::npos) << e;
  e = errorOf("lcm_url: udpm://\nhosts: [{role: a, hostname: r, interface: eth0, address: 10.0.0.1},"
              " {role: b, hostname: r, interface: eth0, address: 10.0.0.2}]\n");
  EXPECT_NE(e.find("hosts[1].hostname 'r' appears twice"), std::string::npos) << e;
  e = errorOf("lcm_url: udpm://\nhosts: [{role: a, hostname: r, interface: eth0, address: 10.0.0.1, lcm: maybe}]\n");
  EXPECT_NE(e.find("hosts[0].lcm must be true or false, got 'maybe'"), std::string::npos) << e;
  e = errorOf("lcm_url: udpm://\ncable_model: rubber\nhosts: [{role: a, hostname: r, interface: e, address: 10.0.0.1}]\n");
  EXPECT_NE(e.find("cable_model must be ideal or elastic, got 'rubber'"), std::string::npos) << e;
  e = errorOf("lcm_url: udpm://\nhost: []\n");
  EXPECT_NE(e.find("host is not a known key"), std::string::npos) << e;
}

TEST(LcmUrlCheck, TtlAgainstTheNumberOfHosts) {
  const auto u = parseUdpmUrl("udpm://239.255.76.68:7701?recv_buf_size=100&ttl=1");
  ASSERT_TRUE(u.has_value());
  EXPECT_EQ(u->group, "239.255.76.68");
  EXPECT_EQ(u->port, 7701);
  EXPECT_EQ(u->ttl, 1);
  EXPECT_EQ(parseUdpmUrl("udpm://239.255.76.67")->ttl, 0);   // LCM's default
  EXPECT_FALSE(parseUdpmUrl("tcpq://10.0.0.1:7700").has_value());
  EXPECT_THROW(parseUdpmUrl("udpm://10.0.0.1:7667?ttl=1"), ManifestError);   // not multicast
  EXPECT_THROW(parseUdpmUrl("udpm://239.255.76.67:70000"), ManifestError);

  EXPECT_TRUE(checkUrlForHosts("udpm://239.255.76.67:7667?ttl=0", 1).ok());
  const UrlCheck c = checkUrlForHosts("udpm://239.255.76.67:7667?ttl=0", 2);
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_NE(c.errors[0].find("ttl=0: its messages never leave this host, but the deployment has 2 hosts"),
            std::string::npos) << c.errors[0];
  EXPECT_NE(c.errors[0].find("udpm://239.255.76.67:7667?ttl=1"), std::string::npos) << c.errors[0];
  EXPECT_TRUE(checkUrlForHosts("udpm://239.255.76.67:7667?ttl=1", 3).ok());
  EXPECT_FALSE(checkUrlForHosts("memq://", 2).ok());
  EXPECT_TRUE(checkUrlForHosts("tcpq://10.0.0.1:7700", 2).ok());
}

TEST(LcmUrlCheck, TheInterfaceAndTheRoute) {
  // An interface that does not exist is named.
  UrlCheck c = checkMulticastRoute("udpm://239.255.76.67:7667?ttl=1", 2, "nosuchif0");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.errors[0].find("there is no interface 'nosuchif0'"), std::string::npos) << c.describe();
  // This host's route, whatever it is: with several hosts it must not be lo, with a named
  // interface it must be that one.
  const MulticastRoute r = multicastRoute("239.255.76.67", 7667);
  std::printf("this host: multicast route %s, source %s, error '%s'\n", r.interface.c_str(), r.source.c_str(),
              r.error.c_str());
  c = checkMulticastRoute("udpm://239.255.76.67:7667?ttl=1", 2, "lo");
  if (!r.error.empty()) {
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.describe().find("multicast cannot leave this host: no route to the LCM group 239.255.76.67"),
              std::string::npos) << c.describe();
    EXPECT_NE(c.describe().find("ip route add 224.0.0.0/4 dev lo"), std::string::npos) << c.describe();
  } else {
    ASSERT_FALSE(c.ok()) << "lo with two hosts";
    const std::string expected = r.interface == "lo" ? "is routed via lo, so it never reaches the other 1 host(s)"
                                                     : "leaves on '" + r.interface + "', not on the deployment file's interface 'lo'";
    EXPECT_NE(c.describe().find(expected), std::string::npos) << c.describe();
    EXPECT_TRUE(checkMulticastRoute("udpm://239.255.76.67:7667?ttl=0", 1, "").ok()) << c.describe();
  }
  EXPECT_TRUE(checkMulticastRoute("tcpq://10.0.0.1:7700", 3, "").ok());
}

// The shipped per-host manifests with the shipped deployment file.
LaunchSettings settings() {
  LaunchSettings s;
  s.config_path = LCDR_DEFAULT_CONFIG;
  s.bin_dir = "/opt/lcdr/bin";
  s.environment = {{"PATH", "/usr/bin:/bin"}};
  return s;
}

TEST(PerHostManifests, TakeTheUrlHostsAndCableModelFromTheDeploymentFile) {
  const HostsFile hosts = loadHostsFile(kDeploy + "/deployment.yaml");
  for (const char* name : {"robot-sim", "robot-hardware", "control", "supervisor"}) {
    const Manifest m = loadManifest(kDeploy + "/" + name + ".yaml");
    const Deployment d = resolveDeployment(m, settings());
    EXPECT_EQ(d.lcm_url, hosts.lcm_url) << name;
    EXPECT_EQ(d.host_count, hosts.lcmHostCount()) << name;
    EXPECT_EQ(d.host_role, m.host) << name;
    EXPECT_EQ(d.cable_model, hosts.cable_model) << name;
    EXPECT_TRUE(cableModelProblems(d, d.cable_model, LCDR_DEFAULT_CONFIG).empty()) << name;
  }
  const Deployment control = resolveDeployment(loadManifest(kDeploy + "/control.yaml"), settings());
  const HostEntry& own = *hosts.find("control");
  const ProcessSpec& bridge = control.processes.back();
  EXPECT_EQ(bridge.name, "dds-bridge");
  const std::string args = describeDeployment(control);
  EXPECT_NE(args.find("--interfaces 127.0.0.1," + own.address), std::string::npos) << args;
  EXPECT_NE(args.find("--peers 127.0.0.1," + hosts.find("supervisor")->address), std::string::npos) << args;
  EXPECT_EQ(control.host_interface, own.interface);
  EXPECT_EQ(control.processes[0].argv.back(), hosts.cable_model);   // estimator --cable-model
  // --lcm-url overrides the deployment file's URL as it does a manifest's.
  LaunchSettings s = settings();
  s.lcm_url = "udpm://239.255.76.70:7800?ttl=1";
  EXPECT_EQ(resolveDeployment(loadManifest(kDeploy + "/control.yaml"), s).lcm_url, s.lcm_url);
}

TEST(PerHostManifests, ErrorsOfTheDeploymentKeys) {
  testing::TempDir dir;
  std::ofstream(dir.path() + "/d.yaml") << kTwoHosts;
  const std::string body = "processes:\n  - name: a\n    command: [/bin/true]\n";
  auto resolve = [&](const std::string& head) {
    try {
      std::ofstream(dir.path() + "/m.yaml") << head << body;
      resolveDeployment(loadManifest(dir.path() + "/m.yaml"), settings());
    } catch (const ManifestError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(resolve("deployment: d.yaml\n").find("deployment needs host: ROLE"), std::string::npos);
  EXPECT_NE(resolve("host: robot\n").find("host needs deployment: FILE"), std::string::npos);
  std::string e = resolve("deployment: d.yaml\nhost: kitchen\n");
  EXPECT_NE(e.find("host 'kitchen' is not a role of"), std::string::npos) << e;
  EXPECT_NE(e.find("its roles: robot, control, supervisor"), std::string::npos) << e;
  e = resolve("deployment: missing.yaml\nhost: robot\n");
  EXPECT_NE(e.find("missing.yaml: cannot read the deployment file"), std::string::npos) << e;
  EXPECT_EQ(resolve("deployment: d.yaml\nhost: robot\n"), "no error");
  EXPECT_EQ(resolve("deployment: \"${D}\"\nhost: robot\ndefaults: {D: d.yaml}\n"), "no error");
}

TEST(CableModelCheck, TheSimAndTheEstimatorMustAgree) {
  Deployment d;
  auto proc = [](const std::string& name, std::vector<std::string> argv) {
    ProcessSpec p;
    p.name = name;
    p.argv = std::move(argv);
    return p;
  };
  // The shipped config's own defaults disagree: sim.cable_model ideal, compensate_stretch true.
  d.processes = {proc("sim", {"/b/lcdr-sim", "--mode", "realtime"}), proc("estimator", {"/b/lcdr-estimator"})};
  EXPECT_EQ(effectiveCableModel(d.processes[0], LCDR_DEFAULT_CONFIG), "ideal");
  EXPECT_EQ(effectiveCableModel(d.processes[1], LCDR_DEFAULT_CONFIG), "elastic");
  auto problems = cableModelProblems(d, "", LCDR_DEFAULT_CONFIG);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("the simulator 'sim' runs ideal cables but the estimator 'estimator' assumes elastic"),
            std::string::npos) << problems[0];
  d.processes[1].argv = {"/b/lcdr-estimator", "--cable-model", "ideal"};
  EXPECT_TRUE(cableModelProblems(d, "", LCDR_DEFAULT_CONFIG).empty());
  // One host only, against the deployment file's setting.
  d.processes = {proc("estimator", {"/b/lcdr-estimator", "--cable-model=ideal"}), proc("x", {"/bin/true"})};
  problems = cableModelProblems(d, "elastic", LCDR_DEFAULT_CONFIG);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("deployment file says cable_model: elastic"), std::string::npos) << problems[0];
  EXPECT_EQ(effectiveCableModel(d.processes[1], LCDR_DEFAULT_CONFIG), "");
}

heartbeat_t goodHeartbeat(const std::string& host, int pid, const std::string& name) {
  heartbeat_t h = testing::heartbeatOf(name, pid, heartbeat_t::STATE_RUNNING, host);
  h.num_counters = 1;
  h.counter_names = {"tx_X"};
  h.counter_values = {1};
  return h;
}

// The launcher checks a HEARTBEAT by the contract (contract::validateHeartbeat, tested in
// libs/contract): a bad one is counted and never listed.
TEST(HeartbeatValidation, RejectsWhatCannotBeTrusted) {
  heartbeat_t h = goodHeartbeat("robot", 3, "sim");
  h.instance_id = "boot:4:1";   // another pid than the sender's
  HealthMonitor m;
  EXPECT_FALSE(m.add(h, 0));
  EXPECT_EQ(m.rejected(), 1);
  EXPECT_NE(m.lastRejection().find("instance_id 'boot:4:1'"), std::string::npos) << m.lastRejection();
  EXPECT_TRUE(m.snapshot(0).empty());
  EXPECT_TRUE(m.add(goodHeartbeat("robot", 3, "sim"), 0));
  EXPECT_EQ(m.snapshot(0).size(), 1u);
}

TEST(HealthAcrossHosts, EqualPidsOnTwoHostsAreTwoProcessesAndNamesConflict) {
  HealthMonitor m;
  // pid 3 on both hosts (pid namespaces, containers, small machines): never merged.
  EXPECT_TRUE(m.add(goodHeartbeat("robot", 3, "sim"), 0));
  EXPECT_TRUE(m.add(goodHeartbeat("control", 3, "estimator"), 0));
  EXPECT_TRUE(m.add(goodHeartbeat("control", 4, "controller"), 0));
  EXPECT_TRUE(m.add(goodHeartbeat("robot", 7, "controller"), 100000));   // a second controller
  const auto s = m.snapshot(200000);
  ASSERT_EQ(s.size(), 4u);
  const std::string table = HealthMonitor::table(s);
  std::printf("%s", table.c_str());
  EXPECT_NE(table.find("host"), std::string::npos);
  const auto conflicts = HealthMonitor::conflicts(s);
  ASSERT_EQ(conflicts.size(), 1u);
  EXPECT_EQ(conflicts[0].name, "controller");
  EXPECT_EQ(conflicts[0].where, (std::vector<std::string>{"control pid 4", "robot pid 7"}));
  // An old instance (silent for more than 1 s) is no conflict: a restart.
  EXPECT_TRUE(HealthMonitor::conflicts(m.snapshot(1'150'000)).empty());
  EXPECT_EQ(HealthMonitor::silentHosts(s, {"robot", "control", "supervisor"}), (std::vector<std::string>{"supervisor"}));
}

// The Supervisor with a real child: a HEARTBEAT with its pid from another host is not its.
class MatchingTest : public ::testing::Test {
 protected:
  MatchingTest() : path_(dir_.path() + "/out.log") {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  }
  ~MatchingTest() override { ::close(fd_); }
  testing::TempDir dir_;
  std::string path_;
  int fd_ = -1;
};

TEST_F(MatchingTest, ByHostAndPidFirstThenByInstanceIdNeverByName) {
  ProcessSpec p;
  p.name = "estimator";
  p.argv = {"/bin/sh", "-c", "exec sleep 30"};
  p.required = true;
  p.heartbeat_timeout = 60000ms;
  p.startup_timeout = 0ms;
  Supervisor s({p}, SupervisorOptions{2000ms, fd_, "control"});
  s.start();
  const pid_t pid = s.processes()[0].pid;
  const std::string id = "boot:" + std::to_string(pid) + ":5";
  // The same name and pid, from the robot host: not ours.
  EXPECT_FALSE(s.heartbeat(HeartbeatSource{"robot", pid, "other:" + std::to_string(pid) + ":1", "estimator"}, 1));
  EXPECT_EQ(s.processes()[0].heartbeat_state, -1);
  // The name alone, from this host but another pid: not ours.
  EXPECT_FALSE(s.heartbeat(HeartbeatSource{"control", pid + 100000, "b:1:1", "estimator"}, 1));
  EXPECT_EQ(s.foreignHeartbeats(), 2);
  // This host and the child's pid: ours; its instance id is learned.
  EXPECT_TRUE(s.heartbeat(HeartbeatSource{"control", pid, id, "estimator"}, 2));
  EXPECT_EQ(s.processes()[0].heartbeat_state, 2);
  EXPECT_EQ(s.processes()[0].instance_id, id);
  // From then on another instance with the same host and pid (a stale sender, a spoof) is not.
  EXPECT_FALSE(s.heartbeat(HeartbeatSource{"control", pid, "boot:" + std::to_string(pid) + ":6", "estimator"}, 3));
  EXPECT_EQ(s.impostorHeartbeats(), 1);
  EXPECT_EQ(s.processes()[0].heartbeat_state, 2);
  EXPECT_TRUE(s.heartbeat(HeartbeatSource{"control", pid, id, "estimator"}, 1));
  EXPECT_EQ(s.processes()[0].heartbeat_state, 1);
  s.stop();
}

}  // namespace
}  // namespace lcdr::launch
