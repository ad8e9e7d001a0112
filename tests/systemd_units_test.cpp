// The systemd units of deploy/systemd: `systemd-analyze verify` on the build-tree variant
// (ExecStart in build/bin, so the binaries exist), the installed variant's paths, and
// `cmake --install` into a DESTDIR.
//
// systemd-analyze verify prints its findings on stderr and exits 0 for many of them (an
// unknown key is "ignoring"), so any line naming one of our units or their directory is a
// failure, whatever the exit code. Other lines (about the host's own units, or the absence
// of a running systemd) are printed and not held against the units; in this container there
// are none. A copy of the template with a bad key checks that the filter sees a finding.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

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

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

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
  units.push_back(dir + "/lcdr.target");
  units.push_back(dir + "/lcdr-sim.target");
  return units;
}

const std::vector<std::string> kNames = {"lcdr@", "lcdr.target", "lcdr-sim.target", "lcdr.env", "/deploy/systemd/"};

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
