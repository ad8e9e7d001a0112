// Self-calibration end to end with the tools (slots 59, 64, 65): a simulated robot that differs
// from its config (lower anchors +-3 mm per coordinate, encoder zeros +-1 mm, EA +-30 %, drawn
// here from a seed and never given to the calibration) runs the calibration mission (lcdr-run
// --deploy inprocess, elastic cables, lockstep; the simulator reads the robot's own config
// through lcdr-run --sim-config, the chain the nominal one), lcdr-calibrate estimates from the
// recording, then the elastic circle runs on the processes (deploy/sim.yaml) with the nominal and
// with the calibrated config, measured against the truth.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "lcdr/calibration/calibration.h"
#include "lcdr/config/config.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// lcdr-run of `scenario` on deploy/sim.yaml, the simulator running `sim_config`; returns
// metrics.json (empty on failure).
struct RunResult {
  int code = -1;          // lcdr-run's exit code
  std::string metrics;    // metrics.json (empty without one)
};

// lcdr-run of `scenario` on `deploy` (deploy/sim.yaml by default), the simulator running
// `sim_config`. lcdr-run exits 1 when the mission was not completed (its verdict, printed here)
// and 2 for a set-up error or a timeout, which always fails the test.
RunResult run(const std::string& scenario, const std::string& sim_config, const std::string& out, int slot,
              const std::string& log_dir, const std::string& deploy = "") {
  std::vector<std::string> argv = {testing::binary("lcdr-run"), scenario, "--out", out, "--sim-config", sim_config,
                                   "--lcm-url", testing::privateLcmUrl(slot), "--timeout", "900"};
  if (!deploy.empty()) argv.insert(argv.end(), {"--deploy", deploy});
  testing::ChildProcess p(argv, log_dir + "/run_" + std::to_string(slot) + ".log");
  RunResult r;
  const bool finished = p.wait(std::chrono::seconds(960), &r.code);
  EXPECT_TRUE(finished) << p.log();
  EXPECT_TRUE(r.code == 0 || r.code == 1) << p.log() << "\n--- launch.log ---\n" << readText(out + "/launch.log");
  r.metrics = readText(out + "/metrics.json");
  if (r.code != 0) std::printf("%s: mission NOT completed (lcdr-run exit %d):\n%s\n", out.c_str(), r.code, p.log().c_str());
  return r;
}

TEST(Calibration, RecordCalibrateAndRunTheElasticCircleAgainstTheTruth) {
  testing::TempDir dir;
  const std::string d = dir.path();
  const config::LcdrConfig nominal = config::loadConfig(LCDR_DEFAULT_CONFIG);

  // The robot as built (seeded here, unknown to lcdr-calibrate).
  config::LcdrConfig truth = nominal;
  std::mt19937 rng(14u);
  std::uniform_real_distribution<double> mm3(-3e-3, 3e-3), mm1(-1e-3, 1e-3), ea(-0.3, 0.3);
  for (auto& cable : truth.robot.cables) {
    if (cable.winch >= 3) {
      for (int i = 0; i < 3; ++i) cable.p_OA[i] += mm3(rng);
    }
  }
  truth.sim.encoder_zero_offset_m.assign(6, 0.0);
  for (double& o : truth.sim.encoder_zero_offset_m) o = mm1(rng);
  truth.robot.cable_axial_stiffness_n *= 1.0 + ea(rng);
  writeText(d + "/truth.yaml", calibration::toYaml(truth, "the simulated robot (test only)"));

  // Scenarios with their config.
  auto scenario = [&](const std::string& name, const std::string& config_path) {
    const std::string path = d + "/" + name + "_" + std::filesystem::path(config_path).stem().string() + ".yaml";
    writeText(path, readText(kSourceDir + "/config/scenarios/" + name + ".yaml") + "config: " + config_path + "\n");
    return path;
  };
  const std::string nominal_path = LCDR_DEFAULT_CONFIG;

  // 1. Record the calibration mission.
  // The recording is what calibration needs; whether the chain completes the mission on a robot
  // that differs from its config is printed, not asserted (README.md, "Calibration").
  // Recorded without the online compliance identification: on a robot whose geometry is off by
  // millimetres it takes the geometry's residuals for compliance (an earlier chain lost the
  // platform 10 s into the mission with it; today's holds, at 4.3 N lowest, and calibrates a
  // little worse: README.md, "Calibration").
  // Recorded without the pair margins for an unknown centre of mass too: with them the encoder
  // zeros came out 0.025-0.036 mm off (0.003-0.009 mm without), README.md, "Calibration".
  config::LcdrConfig recording = nominal;
  recording.estimator.identify_compliance = false;
  recording.robot.com_uncertainty_m = 0.0;
  writeText(d + "/recording.yaml", calibration::toYaml(recording, "the chain while it records the calibration mission"));
  // In process (libs/composition, the same run as on deploy/sim.yaml bit for bit, tests/
  // composition_run_test.cpp): 56 s of mission in ~7 s instead of ~60 s. The circles below run
  // on the processes.
  run(scenario("calibration", d + "/recording.yaml"), d + "/truth.yaml", d + "/calib", 59, d, "inprocess");
  ASSERT_TRUE(std::filesystem::exists(d + "/calib/run.lcmlog"));

  // 2. Calibrate.
  const auto t0 = std::chrono::steady_clock::now();
  testing::ChildProcess cal({testing::binary("lcdr-calibrate"), d + "/calib/run.lcmlog", "--config", nominal_path,
                             "--out", d + "/calibrated.yaml", "--report", d + "/calib/report"},
                            d + "/calibrate.log");
  int code = -1;
  ASSERT_TRUE(cal.wait(std::chrono::seconds(900), &code)) << cal.log();
  const double calib_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(code, 0) << cal.log();
  std::printf("%s\n", cal.log().c_str());
  const calibration::Recording rec = calibration::readRecording(d + "/calib/run.lcmlog", nominal);
  std::printf("benchmark: lcdr-calibrate took %.1f s (wall clock) for a recording of %.1f s (%zu samples)\n", calib_s,
              rec.duration_s, rec.samples.size());
  EXPECT_GT(std::filesystem::file_size(d + "/calib/report/residuals.png"), 1000u);
  const config::LcdrConfig cal_cfg = config::loadConfig(d + "/calibrated.yaml");

  double worst_anchor = 0.0, worst_offset = 0.0;
  for (int k = 6; k < 9; ++k) {
    worst_anchor = std::max(worst_anchor, (cal_cfg.robot.cables[static_cast<std::size_t>(k)].p_OA -
                                           truth.robot.cables[static_cast<std::size_t>(k)].p_OA).cwiseAbs().maxCoeff());
  }
  for (int w = 0; w < 6; ++w) {
    worst_offset = std::max(worst_offset, std::abs(cal_cfg.robot.winches[static_cast<std::size_t>(w)].length_offset_m -
                                                   truth.sim.encoder_zero_offset_m[static_cast<std::size_t>(w)]));
  }
  const double ea_err = cal_cfg.robot.cable_axial_stiffness_n / truth.robot.cable_axial_stiffness_n - 1.0;
  std::printf("errors after calibration: lower anchors %.4f mm, offsets %.4f mm, EA %+.2f %%\n", worst_anchor * 1e3,
              worst_offset * 1e3, ea_err * 100.0);
  // Required: lower anchors within 0.1 mm, offsets within 0.02 mm, EA within 3 % (0.010 mm,
  // 0.008-0.009 mm and 0.01 % seen).
  EXPECT_LT(worst_anchor, 0.1e-3);
  EXPECT_LT(worst_offset, 0.02e-3);
  EXPECT_LT(std::abs(ea_err), 0.03);

  // 3. The elastic circle with the nominal and with the calibrated config, against the truth.
  const RunResult before = run(scenario("paper_circle_elastic", nominal_path), d + "/truth.yaml", d + "/before", 64, d);
  const RunResult after = run(scenario("paper_circle_elastic", d + "/calibrated.yaml"), d + "/truth.yaml", d + "/after", 65, d);
  EXPECT_EQ(after.code, 0) << "the calibrated robot must complete the elastic circle";
  const double rms_before = testing::jsonNumber(before.metrics, "rms_error_m");
  const double rms_after = testing::jsonNumber(after.metrics, "rms_error_m");
  std::printf("elastic circle RMS error against the truth: %.2f um with the nominal config, %.2f um calibrated\n",
              rms_before * 1e6, rms_after * 1e6);
  // Required: within 20 um after calibration (9.1-9.2 um seen, against ~1.5 mm before).
  EXPECT_LT(rms_after, 20e-6);
  EXPECT_GT(rms_before, 10.0 * rms_after);
}

}  // namespace
}  // namespace lcdr
