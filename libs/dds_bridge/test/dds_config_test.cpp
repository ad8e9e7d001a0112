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
  EXPECT_EQ(c.dds.interfaces, (std::vector<std::string>{"127.0.0.1"}));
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
  EXPECT_EQ(c.dds.interfaces, (std::vector<std::string>{"127.0.0.1"}));
  EXPECT_DOUBLE_EQ(c.dds.state_rate_hz, 50.0);
}

TEST(DdsConfig, ErrorsNameKeyAndValue) {
  std::string e = errorOf("domain_id: 0", "domain_id: 300");
  EXPECT_NE(e.find("dds.domain_id"), std::string::npos) << e;
  EXPECT_NE(e.find("300"), std::string::npos) << e;
  e = errorOf("interfaces: \\[127.0.0.1\\]", "interfaces: [127.0.0.1, eth0]");
  EXPECT_NE(e.find("dds.interfaces[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("eth0"), std::string::npos) << e;
  e = errorOf("interfaces: \\[127.0.0.1\\]", "interfaces: [127.0.0.1, 127.0.0.1]");
  EXPECT_NE(e.find("dds.interfaces[1] repeats 127.0.0.1"), std::string::npos) << e;
  e = errorOf("interfaces: \\[127.0.0.1\\]", "interface: 127.0.0.1");   // the one-address key of before
  EXPECT_NE(e.find("dds.interface is now dds.interfaces"), std::string::npos) << e;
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

namespace lcdr::config {
namespace {

// A supervisor host has only the dds: section; a whole lcdr.yaml gives the same section.
TEST(DdsConfig, ADdsOnlyFileIsEnough) {
  const std::string path = ::testing::TempDir() + "/dds_only.yaml";
  std::ofstream(path) << "dds:\n  domain_id: 7\n  interfaces: [127.0.0.1, 10.77.0.3]\n  initial_peers: [10.77.0.2]\n"
                         "  shared_memory: false\n  state_rate_hz: 50.0\n  health_rate_hz: 10.0\n  deadline_ms: 200.0\n"
                         "  stale_ms: 100.0\n  heartbeat_timeout_ms: 500.0\n  ack_timeout_ms: 2000.0\n"
                         "  max_commands_per_s: 20.0\n  command_burst: 10\n";
  const DdsConfig d = loadDdsConfig(path);
  EXPECT_EQ(d.domain_id, 7);
  EXPECT_EQ(d.interfaces, (std::vector<std::string>{"127.0.0.1", "10.77.0.3"}));
  EXPECT_EQ(d.initial_peers, (std::vector<std::string>{"10.77.0.2"}));
  EXPECT_FALSE(d.shared_memory);
  EXPECT_EQ(loadDdsConfig(LCDR_DEFAULT_CONFIG).interfaces, loadConfig(LCDR_DEFAULT_CONFIG).dds.interfaces);
  std::ofstream(path) << "dds:\n  domain_id: 7\n";
  try {
    loadDdsConfig(path);
    ADD_FAILURE() << "an incomplete dds: section was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dds.interfaces is missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lcdr::config
