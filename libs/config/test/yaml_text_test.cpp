// yamlNumber and yamlQuoted against yaml-cpp, the reader every config and case file goes through.
#include "lcdr/config/yaml_text.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

namespace lcdr::config {
namespace {

TEST(YamlText, NumbersReadBackToTheSameDouble) {
  std::mt19937_64 rng(20261224);
  for (int i = 0; i < 20000; ++i) {
    // Any finite double, from its bits: every exponent and mantissa.
    double v = 0.0;
    std::uint64_t bits = rng();
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    const YAML::Node n = YAML::Load("x: " + yamlNumber(v));
    ASSERT_EQ(n["x"].as<double>(), v) << yamlNumber(v);
  }
  EXPECT_EQ(YAML::Load("x: " + yamlNumber(0.1))["x"].as<double>(), 0.1);
  EXPECT_EQ(YAML::Load("x: " + yamlNumber(-0.0))["x"].as<double>(), 0.0);
}

TEST(YamlText, StringsReadBackUnchanged) {
  const std::string cases[] = {"",        "plain",     "a: b # not a comment", "\"quoted\" \\ back",
                               "- dash",  "[list]",    "{map: 1}",             "tab\there, new\nline",
                               "ü ∑ µm",  "null",      "true",                 "  spaces  "};
  for (const std::string& s : cases) {
    const YAML::Node n = YAML::Load("x: " + yamlQuoted(s));
    EXPECT_EQ(n["x"].as<std::string>(), s) << yamlQuoted(s);
  }
}

}  // namespace
}  // namespace lcdr::config
