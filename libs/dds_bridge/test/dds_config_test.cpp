// The dds: section of the config (libs/config): defaults, and errors that name key and value.
#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "lcdr/config/config.h"

namespace lcdr::config {
namespace {

std::string defaultText() {
  std::ifstream in(LCDR_DEFAULT_CONFIG);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string errorOf(const std::string& pattern, const std::string& replacement) {
  const std::string text = defaultText();
  const std::string changed = std::regex_replace(text, std::regex(pattern), replacement, std::regex_constants::format_first_only);
  EXPECT_NE(changed, text) << pattern;
  try {
    parseConfig(changed, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(DdsConfig, DefaultFileIsLoopbackOnDomainZero) {
  const LcdrConfig c = loadConfig(LCDR_DEFAULT_CONFIG);
  EXPECT_EQ(c.dds.domain_id, 0);
  EXPECT_EQ(c.dds.interface, "127.0.0.1");
  ASSERT_EQ(c.dds.initial_peers.size(), 1u);
  EXPECT_EQ(c.dds.initial_peers[0], "127.0.0.1");
  EXPECT_DOUBLE_EQ(c.dds.state_rate_hz, 50.0);
  EXPECT_FALSE(c.dds.security.enabled());
}

TEST(DdsConfig, SectionIsOptional) {
  std::string text = defaultText();
  text = text.substr(0, text.find("\ndds:"));
  const LcdrConfig c = parseConfig(text, "no_dds.yaml");
  EXPECT_EQ(c.dds.domain_id, 0);
  EXPECT_EQ(c.dds.interface, "127.0.0.1");
  EXPECT_DOUBLE_EQ(c.dds.state_rate_hz, 50.0);
}

TEST(DdsConfig, ErrorsNameKeyAndValue) {
  std::string e = errorOf("domain_id: 0", "domain_id: 300");
  EXPECT_NE(e.find("dds.domain_id"), std::string::npos) << e;
  EXPECT_NE(e.find("300"), std::string::npos) << e;
  e = errorOf("interface: 127.0.0.1", "interface: eth0");
  EXPECT_NE(e.find("dds.interface"), std::string::npos) << e;
  EXPECT_NE(e.find("eth0"), std::string::npos) << e;
  e = errorOf("initial_peers: \\[127.0.0.1\\]", "initial_peers: [localhost]");
  EXPECT_NE(e.find("dds.initial_peers[0]"), std::string::npos) << e;
  e = errorOf("deadline_ms: 200.0", "deadline_ms: 10");
  EXPECT_NE(e.find("dds.deadline_ms"), std::string::npos) << e;
  e = errorOf("  state_rate_hz: 50.0", "  state_rat_hz: 5\n  state_rate_hz: 50.0");
  EXPECT_NE(e.find("dds.state_rat_hz is not a known key"), std::string::npos) << e;
  e = errorOf("  command_burst: 10 ", "  command_burst: 10\n  security: {identity_ca: /nonexistent/ca.pem} ");
  EXPECT_NE(e.find("dds.security.identity_ca"), std::string::npos) << e;
  EXPECT_NE(e.find("/nonexistent/ca.pem"), std::string::npos) << e;
}

}  // namespace
}  // namespace lcdr::config
