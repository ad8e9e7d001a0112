// Robot changes: the case files (loadRobotChange, robotChangeYaml) and the Monte Carlo draw
// (drawRobotChanges), without running the chain.
#include "lcdr/composition/robustness.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "lcdr/testing/process.h"

namespace lcdr::composition {
namespace {

// The case files of this process, removed when it ends.
std::string writeTemp(const std::string& name, const std::string& text) {
  static const testing::TempDir dir;
  const std::string path = dir.path() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

void expectSame(const RobotChange& a, const RobotChange& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.ea_scale, b.ea_scale);
  EXPECT_EQ(a.mass_scale, b.mass_scale);
  EXPECT_EQ(a.drum_radius_scale, b.drum_radius_scale);
  EXPECT_EQ(a.drum_dynamics_scale, b.drum_dynamics_scale);
  EXPECT_EQ(a.com_offset_m.has_value(), b.com_offset_m.has_value());
  if (a.com_offset_m && b.com_offset_m) {
    EXPECT_EQ(*a.com_offset_m, *b.com_offset_m);
  }
  EXPECT_EQ(a.encoder_noise_counts, b.encoder_noise_counts);
  EXPECT_EQ(a.tension_noise_n, b.tension_noise_n);
  EXPECT_EQ(a.extra_delay_ms, b.extra_delay_ms);
}

TEST(RobotChanges, DrawsStayWithinTheRangesAndSpanThem) {
  const RobotRanges r;
  const std::vector<RobotChange> draws = drawRobotChanges(2000, 11, r);
  ASSERT_EQ(draws.size(), 2000u);
  double ea_lo = 1e9, ea_hi = 0, m_lo = 1e9, m_hi = 0, com_hi = 0, d_lo = 1e9, d_hi = 0, en_hi = 0, tn_hi = 0;
  std::set<double> delays;
  std::set<std::string> names;
  int ea_below_1 = 0;
  for (const RobotChange& c : draws) {
    names.insert(c.name);
    ASSERT_TRUE(c.com_offset_m && c.encoder_noise_counts && c.tension_noise_n && c.extra_delay_ms);
    EXPECT_GE(c.ea_scale, r.ea_scale_min);
    EXPECT_LE(c.ea_scale, r.ea_scale_max);
    EXPECT_GE(c.mass_scale, r.mass_scale_min);
    EXPECT_LE(c.mass_scale, r.mass_scale_max);
    EXPECT_LE(c.com_offset_m->norm(), r.com_offset_max_m);
    EXPECT_GE(c.drum_radius_scale, r.drum_radius_scale_min);
    EXPECT_LE(c.drum_radius_scale, r.drum_radius_scale_max);
    EXPECT_GE(*c.encoder_noise_counts, 0.0);
    EXPECT_LE(*c.encoder_noise_counts, r.encoder_noise_max_counts);
    EXPECT_GE(*c.tension_noise_n, 0.0);
    EXPECT_LE(*c.tension_noise_n, r.tension_noise_max_n);
    ea_lo = std::min(ea_lo, c.ea_scale), ea_hi = std::max(ea_hi, c.ea_scale);
    m_lo = std::min(m_lo, c.mass_scale), m_hi = std::max(m_hi, c.mass_scale);
    com_hi = std::max(com_hi, c.com_offset_m->norm());
    d_lo = std::min(d_lo, c.drum_radius_scale), d_hi = std::max(d_hi, c.drum_radius_scale);
    en_hi = std::max(en_hi, *c.encoder_noise_counts), tn_hi = std::max(tn_hi, *c.tension_noise_n);
    delays.insert(*c.extra_delay_ms);
    if (c.ea_scale < 1.0) ++ea_below_1;
  }
  EXPECT_EQ(names.size(), draws.size());   // every robot its own name
  EXPECT_LT(ea_lo, 0.52);
  EXPECT_GT(ea_hi, 1.92);
  EXPECT_NEAR(ea_below_1, 1000, 100);      // log-uniform: as many softer as stiffer robots
  EXPECT_LT(m_lo, 0.81);
  EXPECT_GT(m_hi, 1.19);
  EXPECT_GT(com_hi, 0.0099);
  EXPECT_LT(d_lo, 0.9902);
  EXPECT_GT(d_hi, 1.0098);
  EXPECT_GT(en_hi, 0.99);
  EXPECT_GT(tn_hi, 0.99);
  EXPECT_EQ(delays, (std::set<double>{0.0, 1.0}));
}

TEST(RobotChanges, TheSeedDecidesTheRobots) {
  const auto a = drawRobotChanges(20, 7), b = drawRobotChanges(20, 7), c = drawRobotChanges(20, 8);
  for (std::size_t i = 0; i < a.size(); ++i) expectSame(a[i], b[i]);
  EXPECT_NE(a[0].ea_scale, c[0].ea_scale);
  EXPECT_EQ(a[3].name, "mc7_3");
  EXPECT_THROW(drawRobotChanges(-1, 1), std::invalid_argument);
  RobotRanges empty;
  empty.ea_scale_min = 3.0;   // above its max
  EXPECT_THROW(drawRobotChanges(1, 1, empty), std::invalid_argument);
}

TEST(RobotChanges, ACaseFileReadsBackToTheSameChange) {
  int i = 0;
  for (const RobotChange& c : drawRobotChanges(200, 3)) {
    const std::string path = writeTemp("drawn" + std::to_string(i++) + ".yaml", robotChangeYaml(c));
    RobotChange back = loadRobotChange(path);
    back.source = c.source;
    expectSame(c, back);
  }
  RobotChange plain;   // nothing but the scales, and text that needs quoting
  plain.name = "odd \"name\" \\ here";
  plain.description = "EA: x 1.5, # not a comment";
  plain.ea_scale = 1.5;
  plain.drum_dynamics_scale = 0.5;
  RobotChange back = loadRobotChange(writeTemp("plain.yaml", robotChangeYaml(plain)));
  expectSame(plain, back);
}

TEST(RobotChanges, ABadCaseFileIsRefusedNamingTheKey) {
  const auto refused = [](const std::string& text, const std::string& part) {
    const std::string path = writeTemp("bad.yaml", text);
    try {
      loadRobotChange(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  refused("name: x\nsim: {ea_scale: 20}\n", "sim.ea_scale must be in [0.1, 10], got 20");
  refused("name: x\nsim: {mass: 2}\n", "sim.mass is not a key");
  refused("name: x\nsim: {drum_dynamics_scale: 0}\n", "sim.drum_dynamics_scale must be in [0.1, 10], got 0");
  refused("name: x\nsim: {tension_noise_n: loud}\n", "sim.tension_noise_n must be a number");
  refused("name: x\nsim: {com_offset_m: [0, 0]}\n", "sim.com_offset_m must be a list of 3 numbers");
  refused("sim: {ea_scale: 2}\n", "name must be a non-empty string");
  refused("name: x\nwhat: 1\n", "what is not a key");
}

}  // namespace
}  // namespace lcdr::composition
