// The robustness suite (config/robustness/*.yaml on the elastic circle and the elastic
// disturbance) through lcdr-sweep --suite, two runs at a time: every run must complete, and
// the targets the stack meets are asserted here; robustness.md names every figure that misses
// its target (the report of the suite says which, and why).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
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

// A suite of cases (name, the case's sim map) through lcdr-sweep on one scenario: its rows, its
// exit code in *code.
std::vector<Row> sweepCases(const testing::TempDir& dir, const std::string& scenario,
                            const std::vector<std::pair<std::string, std::string>>& cases, int* code) {
  const std::string case_dir = dir.path() + "/cases", out = dir.path() + "/out";
  std::filesystem::create_directories(case_dir);
  for (const auto& [name, sim] : cases) {
    std::ofstream(case_dir + "/" + name + ".yaml") << "name: " << name << "\ndescription: " << name << "\nsim: " << sim << "\n";
  }
  testing::ChildProcess sweep({testing::binary("lcdr-sweep"), scenario, "--suite", case_dir, "--out", out, "--jobs", "2"},
                              dir.path() + "/sweep.log");
  *code = -1;
  EXPECT_TRUE(sweep.wait(std::chrono::seconds(120), code)) << sweep.log();
  std::printf("%s\n", testing::readFile(out + "/robustness.md").c_str());
  return readTsv(out + "/robustness.tsv");
}

TEST(Robustness, SuiteRunsAndEveryCaseMeetsEveryTarget) {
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
  ASSERT_EQ(rows.size(), 2u * 20u);   // 20 cases x 2 scenarios
  // Every case meets every target (libs/composition/robustness.h), each asserted here on its
  // own so that a failure names it: no true tension below 10 N, no LOST estimate, the circle's
  // RMS and max error, the disturbance settled within 0.3 s (docs/stability.md, "The centre of
  // mass identified, and the walk at 12").
  for (const Row& r : rows) {
    const std::string what = r.at("case") + " on " + r.at("scenario");
    const bool disturbance = r.at("disturbance") == "1";
    const double rms = std::stod(r.at("rms_error_m")), max = std::stod(r.at("max_error_m"));
    const double t_min = std::stod(r.at("min_tension_n")), settling = std::stod(r.at("settling_time_s"));
    const long lost = std::stol(r.at("estimates_lost"));
    EXPECT_EQ(r.at("completed"), "1") << what;
    EXPECT_TRUE(std::isfinite(rms) && std::isfinite(max) && std::isfinite(t_min)) << what;
    EXPECT_GE(t_min, 10.0) << what;
    EXPECT_EQ(lost, 0) << what;
    if (!disturbance) {
      EXPECT_LE(rms, 0.1e-3) << what;
      EXPECT_LE(max, 0.3e-3) << what;
    } else {
      EXPECT_GE(settling, 0.0) << what << ": never settled";
      EXPECT_LE(settling, 0.3) << what;
    }
    EXPECT_EQ(r.at("pass"), "1") << what;
    // What the estimator identified (the log's last POSE_ESTIMATE): the cables' compliance
    // scale where EA differs alone, the centre of mass's offset where it alone differs. The
    // offset is the one the quasi-static tilt needs, 0.8-1 of the simulator's (docs/model.md §10).
    const double c = std::stod(r.at("identified_compliance_scale"));
    const double cx = std::stod(r.at("identified_com_offset_x_m")), cy = std::stod(r.at("identified_com_offset_y_m"));
    const std::map<std::string, double> scale = {{"nominal", 1.0}, {"ea_x0.5", 2.0}, {"ea_x0.8", 1.25},
                                                 {"ea_x1.25", 0.8}, {"ea_x2", 0.5}};
    if (scale.count(r.at("case"))) {
      EXPECT_NEAR(c, scale.at(r.at("case")), 0.02 * scale.at(r.at("case"))) << what;
      EXPECT_LT(std::hypot(cx, cy), 0.5e-3) << what;
    }
    if (r.at("case") == "com_10mm_x") {
      EXPECT_NEAR(c, 1.0, 0.02) << what;
      EXPECT_GT(cx, 7e-3) << what;
      EXPECT_LT(cx, 10.5e-3) << what;
      EXPECT_LT(std::abs(cy), 0.5e-3) << what;
    }
  }
  // Exit 1 exactly when a run misses a target: here none.
  EXPECT_EQ(code, 0);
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

// The velocity filter's walk (estimator.disturbance_walk_mps2_per_sqrt_s) at both ends of the
// range the loop must hold, 5 and 50, on the suite's weakest robots: drums half as heavy, the
// extreme combination, and a 10 mm centre of mass with 1 ms of delay. Without the feedback's
// low-pass the last two were lost at 50 and the first at 25 (docs/stability.md, "The
// feedback's low-pass"). Stable: every run completes, no LOST estimate, no cable below 10 N,
// the circle within its targets, the disturbance settled (at 5 the extreme one is slow).
TEST(Robustness, TheWeakestRobotsHoldForAVelocityFilterWalkFrom5To50) {
  testing::TempDir dir;
  const std::string cases = dir.path() + "/cases";
  std::filesystem::create_directories(cases);
  for (const char* name : {"16_combo_extremes.yaml", "17_drum_dynamics_x0.5.yaml", "19_com_delay.yaml"}) {
    std::filesystem::copy_file(kSourceDir + "/config/robustness/" + name, cases + "/" + name);
  }
  const std::string base = testing::readFile(kSourceDir + "/config/lcdr.yaml");
  const std::string key = "  disturbance_walk_mps2_per_sqrt_s: ";
  const std::size_t at = base.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::size_t eol = base.find('\n', at);
  for (const char* walk : {"5.0", "50.0"}) {
    const std::string config = dir.path() + "/walk" + walk + ".yaml", out = dir.path() + "/out" + walk;
    std::ofstream(config) << base.substr(0, at) << key << walk << base.substr(eol);
    testing::ChildProcess sweep({testing::binary("lcdr-sweep"), kSourceDir + "/config/scenarios/paper_circle_elastic.yaml",
                                 kSourceDir + "/config/scenarios/disturbance_elastic.yaml", "--suite", cases, "--config",
                                 config, "--out", out, "--jobs", "2"},
                                dir.path() + "/sweep" + walk + ".log");
    int code = -1;
    ASSERT_TRUE(sweep.wait(std::chrono::seconds(300), &code)) << sweep.log();
    std::printf("walk %s:\n%s\n", walk, testing::readFile(out + "/robustness.md").c_str());
    const std::vector<Row> rows = readTsv(out + "/robustness.tsv");
    ASSERT_EQ(rows.size(), 6u);
    for (const Row& r : rows) {
      const std::string what = r.at("case") + " on " + r.at("scenario") + ", walk " + walk;
      EXPECT_EQ(r.at("completed"), "1") << what;
      EXPECT_EQ(std::stol(r.at("estimates_lost")), 0) << what;
      EXPECT_GE(std::stod(r.at("min_tension_n")), 10.0) << what;
      if (r.at("disturbance") == "1") {
        EXPECT_GE(std::stod(r.at("settling_time_s")), 0.0) << what << ": never settled";
      } else {
        EXPECT_LE(std::stod(r.at("rms_error_m")), 0.1e-3) << what;
        EXPECT_LE(std::stod(r.at("max_error_m")), 0.3e-3) << what;
      }
    }
  }
}

// A scenario's encoder fault is the simulated robot's, in a sweep as in lcdr-run (one rule,
// composition::scenarioOptions): the 20 mm jump of fault_encoder_jump.yaml must be isolated
// (DEGRADED from the jump on, winch 3 excluded) and the circle completed, on the robot as
// modelled and on one that differs from it (EA x 0.5 on the elastic circle).
TEST(Robustness, ASweepRunsTheScenariosEncoderFault) {
  testing::TempDir dir;
  std::string scenario = testing::readFile(kSourceDir + "/config/scenarios/fault_encoder_jump.yaml");
  const std::string ideal = "cable_model: ideal";
  ASSERT_NE(scenario.find(ideal), std::string::npos);
  scenario.replace(scenario.find(ideal), ideal.size(), "cable_model: elastic");
  std::ofstream(dir.path() + "/jump_elastic.yaml") << scenario;
  int code = -1;
  const std::vector<Row> rows =
      sweepCases(dir, dir.path() + "/jump_elastic.yaml", {{"as_modelled", "{}"}, {"soft", "{ea_scale: 0.5}"}}, &code);
  EXPECT_EQ(code, 0);
  ASSERT_EQ(rows.size(), 2u);
  for (const Row& r : rows) {
    // 2.5 s of the 6 s run after the jump: ~3500 DEGRADED samples, none LOST.
    EXPECT_GT(std::stol(r.at("estimates_degraded")), 3000) << r.at("case");
    EXPECT_EQ(std::stol(r.at("estimates_lost")), 0) << r.at("case");
    EXPECT_EQ(r.at("pass"), "1") << r.at("case");
  }
}

// A robot the loop cannot hold (14 ms of extra delay, beyond the delay margin of
// docs/stability.md) beside one it can: the sweep must mark the miss and exit 1, so that a
// script or CI running a suite sees it.
TEST(Robustness, ACaseThatMissesATargetFailsTheSweep) {
  testing::TempDir dir;
  int code = -1;
  const std::vector<Row> rows = sweepCases(dir, kSourceDir + "/config/scenarios/paper_circle_elastic.yaml",
                                           {{"as_modelled", "{}"}, {"late", "{extra_delay_ms: 14}"}}, &code);
  EXPECT_EQ(code, 1);
  ASSERT_EQ(rows.size(), 2u);
  for (const Row& r : rows) EXPECT_EQ(r.at("pass"), r.at("case") == "late" ? "0" : "1") << r.at("case");
  EXPECT_NE(testing::readFile(dir.path() + "/out/robustness.md").find("FAIL"), std::string::npos);
}

}  // namespace
}  // namespace lcdr
