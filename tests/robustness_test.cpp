// The robustness suite (config/robustness/*.yaml on the elastic circle and the elastic
// disturbance) through lcdr-sweep --suite, two runs at a time: every run must complete, and
// the targets the stack meets are asserted here; robustness.md names every figure that misses
// its target (the report of the suite says which, and why).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;

using Row = std::map<std::string, std::string>;

std::vector<Row> readTsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, '\t')) cells.push_back(cell);
    if (header.empty()) {
      header = cells;
      continue;
    }
    Row r;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) r[header[i]] = cells[i];
    rows.push_back(r);
  }
  return rows;
}

TEST(Robustness, SuiteRunsAndMeetsTheTargetsItMeets) {
  testing::TempDir dir;
  const std::string out = dir.path() + "/robustness";
  const auto start = std::chrono::steady_clock::now();
  testing::ChildProcess sweep({testing::binary("lcdr-sweep"), kSourceDir + "/config/scenarios/paper_circle_elastic.yaml",
                               kSourceDir + "/config/scenarios/disturbance_elastic.yaml", "--suite",
                               kSourceDir + "/config/robustness", "--out", out, "--jobs", "2"},
                              dir.path() + "/sweep.log");
  int code = -1;
  ASSERT_TRUE(sweep.wait(std::chrono::seconds(400), &code)) << sweep.log();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(code == 0 || code == 1) << sweep.log();
  std::printf("%s\nthe suite took %.1f s of wall time\n", testing::readFile(out + "/robustness.md").c_str(), wall);
  const std::vector<Row> rows = readTsv(out + "/robustness.tsv");
  ASSERT_EQ(rows.size(), 2u * 19u);   // 19 cases x 2 scenarios
  // The targets (libs/composition/robustness.h) each case meets today, asserted so that they
  // stay met: T = no true tension below 10 N, L = no LOST estimate, P = the circle's RMS and max
  // error, S = the disturbance settles within 0.3 s. What a case misses is not asserted; it is
  // marked in robustness.md and explained in docs/stability.md ("The velocity filter with the
  // setpoints as input"): every case holds the circle and the disturbance settles, except the
  // extreme combination, whose estimate is 40-60 um off for a second after the load changes
  // (its centre of mass, which the chain does not know).
  const std::map<std::string, std::string> meets = {
      {"nominal", "TLPS"},          {"ea_x0.5", "TLPS"},         {"ea_x0.8", "TLPS"},
      {"ea_x1.25", "TLPS"},         {"ea_x2", "TLPS"},           {"mass_-20%", "TLPS"},
      {"mass_+20%", "TLPS"},        {"com_10mm_x", "TLPS"},          {"com_10mm_z", "TLPS"},
      {"com_7mm_xy", "TLPS"},       {"drum_-1%", "TLPS"},        {"drum_+1%", "TLPS"},
      {"noise", "TLPS"},            {"delay_1ms", "TLPS"},       {"combo_soft_heavy", "TLPS"},
      {"combo_stiff_light", "TLPS"}, {"combo_extremes", "TLP"},   {"drum_dynamics_x0.5", "TLPS"},
      {"drum_dynamics_x2", "TLPS"}};
  for (const Row& r : rows) {
    const std::string what = r.at("case") + " on " + r.at("scenario");
    const bool disturbance = r.at("disturbance") == "1";
    const double rms = std::stod(r.at("rms_error_m")), max = std::stod(r.at("max_error_m"));
    const double t_min = std::stod(r.at("min_tension_n")), settling = std::stod(r.at("settling_time_s"));
    const long lost = std::stol(r.at("estimates_lost"));
    EXPECT_EQ(r.at("completed"), "1") << what;
    EXPECT_TRUE(std::isfinite(rms) && std::isfinite(max) && std::isfinite(t_min)) << what;
    ASSERT_TRUE(meets.count(r.at("case"))) << "a case without expectations: " << r.at("case");
    const std::string& m = meets.at(r.at("case"));
    if (m.find('T') != std::string::npos) {
      EXPECT_GE(t_min, 10.0) << what;
    }
    if (m.find('L') != std::string::npos) {
      EXPECT_EQ(lost, 0) << what;
    }
    if (!disturbance && m.find('P') != std::string::npos) {
      EXPECT_LE(rms, 0.1e-3) << what;
      EXPECT_LE(max, 0.3e-3) << what;
    }
    if (disturbance && m.find('S') != std::string::npos) {
      EXPECT_GE(settling, 0.0) << what << ": never settled";
      EXPECT_LE(settling, 0.3) << what;
    }
  }
  // Exit 1 exactly when a run misses a target.
  const bool all_pass = std::all_of(rows.begin(), rows.end(), [](const Row& r) { return r.at("pass") == "1"; });
  EXPECT_EQ(code, all_pass ? 0 : 1);
  EXPECT_TRUE(std::ifstream(out + "/robustness.png").good());
}

// Robots drawn at random within the suite's ranges, every property at once (a fixed seed: the
// same robots every run). Each must meet every target.
TEST(Robustness, MonteCarloRobotsMeetEveryTarget) {
  testing::TempDir dir;
  const std::string out = dir.path() + "/mc";
  testing::ChildProcess sweep({testing::binary("lcdr-sweep"), kSourceDir + "/config/scenarios/paper_circle_elastic.yaml",
                               kSourceDir + "/config/scenarios/disturbance_elastic.yaml", "--monte-carlo", "6",
                               "--seed", "20261224", "--out", out, "--jobs", "2"},
                              dir.path() + "/sweep.log");
  int code = -1;
  ASSERT_TRUE(sweep.wait(std::chrono::seconds(300), &code)) << sweep.log();
  std::printf("%s\n", testing::readFile(out + "/robustness.md").c_str());
  EXPECT_EQ(code, 0) << sweep.log();
  const std::vector<Row> rows = readTsv(out + "/robustness.tsv");
  ASSERT_EQ(rows.size(), 2u * 6u);
  for (const Row& r : rows) EXPECT_EQ(r.at("pass"), "1") << r.at("case") << " on " << r.at("scenario");
  EXPECT_TRUE(std::filesystem::exists(out + "/cases/mc20261224_5.yaml"));
}

}  // namespace
}  // namespace lcdr
