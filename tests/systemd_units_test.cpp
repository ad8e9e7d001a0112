// The systemd units of deploy/systemd: `systemd-analyze verify` on the build-tree variant
// (ExecStart in build/bin, so the binaries exist), the installed variant's paths, and
// `cmake --install` into a DESTDIR.
//
// systemd-analyze verify prints its findings on stderr and exits 0 for many of them (an
// unknown key is "ignoring"), so any line naming one of our units or their directory is a
// failure, whatever the exit code. Other lines (about the host's own units, or the absence
// of a running systemd) are printed and not held against the units; in this container there
// are none. A copy of the template with a bad key checks that the filter sees a finding.
//
// This machine runs no systemd, so the units are not started here; instead each ExecStart
// line of the build-tree units is expanded as systemd does (%i, ${LCDR_CONFIG} as one word,
// $LCDR_ARGS split at blanks, from the env files) and run on a private bus (LCM slot 93):
// every process must publish HEARTBEAT under its instance name and exit 0 on SIGTERM (which
// Restart=on-failure takes as a clean stop).
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

namespace fs = std::filesystem;

const std::string kBuildTreeUnits = std::string(LCDR_BINARY_DIR) + "/deploy/systemd/build-tree";
const std::string kInstalledUnits = std::string(LCDR_BINARY_DIR) + "/deploy/systemd/installed";
const std::vector<std::string> kProcesses = {"sim", "estimator", "controller", "planner"};

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

using testing::readFile;

struct Verify {
  int code = -1;
  std::string output;
  std::vector<std::string> about_units;   // lines naming our units
  std::vector<std::string> other;
};

// systemd-analyze verify on `units` (paths); lines mentioning any of `names` are findings.
Verify verify(const std::vector<std::string>& units, const std::vector<std::string>& names) {
  std::string line = shellQuote(LCDR_SYSTEMD_ANALYZE) + " verify --man=no";
  for (const auto& u : units) line += " " + shellQuote(u);
  Verify v;
  v.code = testing::runCommand({"/bin/sh", "-c", line + " 2>&1"}, &v.output);
  std::istringstream in(v.output);
  for (std::string l; std::getline(in, l);) {
    if (l.empty()) continue;
    bool ours = false;
    for (const auto& n : names) ours = ours || l.find(n) != std::string::npos;
    (ours ? v.about_units : v.other).push_back(l);
  }
  return v;
}

std::vector<std::string> buildTreeUnitPaths(const std::string& dir) {
  std::vector<std::string> units;
  for (const auto& p : kProcesses) units.push_back(dir + "/lcdr@" + p + ".service");
  // The processes that need a bus or DDS are verified, not run (below).
  for (const char* p : {"drive-gateway", "dds-bridge"}) units.push_back(dir + "/lcdr@" + p + ".service");
  units.push_back(dir + "/lcdr.target");
  units.push_back(dir + "/lcdr-sim.target");
  units.push_back(dir + "/lcdr-hardware.target");
  for (const char* t : {"lcdr-robot-sim.target", "lcdr-robot-hardware.target", "lcdr-control.target"})
    units.push_back(dir + "/" + t);   // one per host role of a multi-host deployment
  return units;
}

const std::vector<std::string> kNames = {"lcdr@",    "lcdr.target", "lcdr-sim.target", "lcdr-hardware.target",
                                         "lcdr-robot-sim.target", "lcdr-robot-hardware.target",
                                         "lcdr-control.target", "lcdr.env", "robot.conf",  "/deploy/systemd/"};

TEST(SystemdUnits, VerifyFindsNothingInTheUnits) {
  if (std::string(LCDR_SYSTEMD_ANALYZE).empty()) GTEST_SKIP() << "systemd-analyze is not installed (package systemd)";
  for (const auto& p : kProcesses) ASSERT_TRUE(fs::exists(testing::binary("lcdr-" + p))) << p;
  const Verify v = verify(buildTreeUnitPaths(kBuildTreeUnits), kNames);
  std::cout << "systemd-analyze verify output (" << v.output.size() << " bytes, exit " << v.code << "):\n"
            << v.output;
  EXPECT_EQ(v.code, 0) << v.output;
  EXPECT_TRUE(v.about_units.empty()) << v.output;
  for (const auto& l : v.other) std::cout << "not about our units: " << l << "\n";
}

TEST(SystemdUnits, VerifyReportsABrokenCopy) {
  if (std::string(LCDR_SYSTEMD_ANALYZE).empty()) GTEST_SKIP() << "systemd-analyze is not installed (package systemd)";
  testing::TempDir dir;
  std::string unit = readFile(kBuildTreeUnits + "/lcdr@.service");
  const auto pos = unit.find("Restart=on-failure");
  ASSERT_NE(pos, std::string::npos);
  unit.insert(pos, "Restartt=always\n");   // a misspelt key: systemd ignores it, with a warning
  std::ofstream(dir.path() + "/lcdr@.service") << unit;
  Verify v = verify({dir.path() + "/lcdr@sim.service"}, kNames);
  ASSERT_FALSE(v.about_units.empty()) << v.output;
  EXPECT_NE(v.output.find("Restartt"), std::string::npos) << v.output;

  // An instance whose program does not exist (a process that is not built) is an error.
  std::ofstream(dir.path() + "/lcdr@.service") << readFile(kBuildTreeUnits + "/lcdr@.service");
  v = verify({dir.path() + "/lcdr@no-such-process.service"}, kNames);
  EXPECT_NE(v.code, 0) << v.output;
  EXPECT_NE(v.output.find("lcdr-no-such-process is not executable"), std::string::npos) << v.output;
}

TEST(SystemdUnits, UnitsReadTheEnvironmentFileAndRestartOnFailure) {
  const std::string unit = readFile(kInstalledUnits + "/lcdr@.service");
  EXPECT_NE(unit.find("\nExecStart=" + std::string(LCDR_INSTALL_BINDIR) +
                      "/lcdr-%i --config ${LCDR_CONFIG} --name %i $LCDR_ARGS\n"),
            std::string::npos) << unit;
  EXPECT_NE(unit.find("\nEnvironmentFile=" + std::string(LCDR_SYSCONF_DIR) + "/lcdr.env\n"), std::string::npos) << unit;
  EXPECT_NE(unit.find("\nEnvironmentFile=-" + std::string(LCDR_SYSCONF_DIR) + "/%i.env\n"), std::string::npos) << unit;
  for (const char* key : {"\nRestart=on-failure\n", "\nRestartSec=", "\nStartLimitBurst=", "\nStartLimitIntervalSec=",
                          "\nRestartPreventExitStatus=2\n", "\nPartOf=lcdr.target\n"}) {
    EXPECT_NE(unit.find(key), std::string::npos) << key;
  }
  const std::string env = readFile(kInstalledUnits + "/lcdr.env");
  EXPECT_NE(env.find("\nLCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=0\n"), std::string::npos) << env;
  EXPECT_NE(env.find("\nLCDR_CONFIG=" + std::string(LCDR_SYSCONF_DIR) + "/lcdr.yaml\n"), std::string::npos) << env;
  const std::string target = readFile(kInstalledUnits + "/lcdr.target");
  EXPECT_NE(target.find("Wants=lcdr@estimator.service lcdr@controller.service lcdr@planner.service"), std::string::npos);
  const std::string sim = readFile(kInstalledUnits + "/lcdr-sim.target");
  EXPECT_NE(sim.find("Wants=lcdr.target lcdr@sim.service"), std::string::npos) << sim;
  EXPECT_NE(sim.find("Conflicts=lcdr-hardware.target"), std::string::npos) << sim;
}

// NAME=value lines of a systemd EnvironmentFile (no quotes used in ours).
std::map<std::string, std::string> readEnvFile(const std::string& path) {
  std::map<std::string, std::string> env;
  std::istringstream in(readFile(path));
  for (std::string l; std::getline(in, l);) {
    if (l.empty() || l[0] == '#') continue;
    const auto eq = l.find('=');
    if (eq != std::string::npos) env[l.substr(0, eq)] = l.substr(eq + 1);
  }
  return env;
}

std::vector<std::string> splitBlanks(const std::string& s) {
  std::vector<std::string> words;
  std::istringstream in(s);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

TEST(SystemdUnits, ExecStartRunsEachProcessUnderItsName) {
  const std::string unit = readFile(kBuildTreeUnits + "/lcdr@.service");
  const auto start = unit.find("\nExecStart=");
  ASSERT_NE(start, std::string::npos) << unit;
  const std::string exec = unit.substr(start + 11, unit.find('\n', start + 1) - start - 11);
  const auto common = readEnvFile(kBuildTreeUnits + "/lcdr.env");
  ASSERT_EQ(common.count("LCDR_CONFIG"), 1u);
  ASSERT_EQ(common.count("LCM_DEFAULT_URL"), 1u);
  const std::string url = testing::privateLcmUrl(93);   // not the env file's deployment bus

  testing::TempDir dir;
  std::vector<std::unique_ptr<testing::ChildProcess>> processes;
  for (const auto& name : kProcesses) {
    auto env = common;
    if (fs::exists(kBuildTreeUnits + "/" + name + ".env")) {
      for (const auto& [k, v] : readEnvFile(kBuildTreeUnits + "/" + name + ".env")) env[k] = v;
    }
    std::vector<std::string> argv;
    for (std::string word : splitBlanks(exec)) {
      for (auto p = word.find("%i"); p != std::string::npos; p = word.find("%i")) word.replace(p, 2, name);
      if (word == "${LCDR_CONFIG}") {
        argv.push_back(env["LCDR_CONFIG"]);
      } else if (word == "$LCDR_ARGS") {
        for (const auto& a : splitBlanks(env["LCDR_ARGS"])) argv.push_back(a);
      } else {
        ASSERT_EQ(word.find('$'), std::string::npos) << "unexpected variable in " << exec;
        argv.push_back(word);
      }
    }
    ASSERT_TRUE(fs::exists(argv[0])) << argv[0];
    processes.push_back(std::make_unique<testing::ChildProcess>(argv, dir.path() + "/" + name + ".log",
                                                                std::vector<std::string>{"LCM_DEFAULT_URL=" + url}));
  }

  std::map<std::string, int> heartbeats;
  lcmio::Node node("systemd_units_test", url);
  node.subscribe<heartbeat_t>(channels::HEARTBEAT, [&](const heartbeat_t& h) { ++heartbeats[h.name]; });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  auto allSeen = [&] {
    for (const auto& n : kProcesses) {
      if (heartbeats[n] < 3) return false;
    }
    return true;
  };
  while (std::chrono::steady_clock::now() < deadline && !allSeen()) node.handle(50);
  for (std::size_t i = 0; i < kProcesses.size(); ++i) {
    EXPECT_GE(heartbeats[kProcesses[i]], 3) << kProcesses[i] << ":\n" << processes[i]->log();
    ASSERT_TRUE(processes[i]->running()) << kProcesses[i] << ":\n" << processes[i]->log();
  }
  for (std::size_t i = 0; i < kProcesses.size(); ++i) {
    EXPECT_EQ(processes[i]->stop(std::chrono::milliseconds(5000)), 0)   // TimeoutStopSec=5
        << kProcesses[i] << " did not exit 0 on SIGTERM:\n" << processes[i]->log();
  }
}

TEST(SystemdUnits, CmakeInstallPutsEverythingInPlaceAndKeepsTheOperatorsFiles) {
  testing::TempDir dest;
  const std::string install = "DESTDIR=" + shellQuote(dest.path()) + " " + shellQuote(LCDR_CMAKE_COMMAND) +
                              " --install " + shellQuote(LCDR_BINARY_DIR) + " 2>&1";
  std::string out;
  ASSERT_EQ(testing::runCommand({"/bin/sh", "-c", install}, &out, std::chrono::seconds(120)), 0) << out;
  const std::string root = dest.path();
  for (const auto& p : kProcesses) {
    EXPECT_TRUE(fs::exists(root + LCDR_INSTALL_BINDIR + "/lcdr-" + p)) << p << "\n" << out;
  }
  for (const char* u : {"lcdr@.service", "lcdr.target", "lcdr-sim.target"}) {
    EXPECT_TRUE(fs::exists(root + LCDR_SYSTEMD_UNIT_DIR + "/" + u)) << u << "\n" << out;
  }
  for (const char* f : {"lcdr.env", "sim.env", "lcdr.yaml"}) {
    EXPECT_TRUE(fs::exists(root + LCDR_SYSCONF_DIR + "/" + f)) << f << "\n" << out;
  }
  EXPECT_EQ(readFile(root + LCDR_SYSTEMD_UNIT_DIR + "/lcdr@.service"), readFile(kInstalledUnits + "/lcdr@.service"));
  // The installed lcdr-spy finds the installed types jar (<bin>/../share/java).
  const std::string spy = root + LCDR_INSTALL_BINDIR + "/lcdr-spy";
  if (fs::exists(testing::binary("lcdr-spy"))) {
    ASSERT_TRUE(fs::exists(spy)) << out;
    std::string command;
    ASSERT_EQ(testing::runCommand({spy, "--print-command"}, &command), 0) << command;
    const std::string jar = fs::path(root + LCDR_INSTALL_BINDIR).parent_path().string() + "/share/java/lcdr_lcmtypes.jar";
    EXPECT_NE(command.find(":" + jar + " "), std::string::npos) << command;
  }

  // The operator edits the env file; a second install keeps it and puts the new one beside it.
  const std::string env = root + LCDR_SYSCONF_DIR + "/lcdr.env";
  std::ofstream(env) << "LCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=1\nLCDR_CONFIG=/etc/lcdr/robot.yaml\n";
  ASSERT_EQ(testing::runCommand({"/bin/sh", "-c", install}, &out, std::chrono::seconds(120)), 0) << out;
  EXPECT_EQ(readFile(env), "LCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=1\nLCDR_CONFIG=/etc/lcdr/robot.yaml\n");
  EXPECT_EQ(readFile(env + ".new"), readFile(kInstalledUnits + "/lcdr.env"));
  EXPECT_NE(out.find("Keeping: " + env), std::string::npos) << out;
}

}  // namespace
}  // namespace lcdr
