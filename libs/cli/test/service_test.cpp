#include "lcdr/cli/service.h"

#include <vector>

#include <gtest/gtest.h>

namespace lcdr::cli {
namespace {

std::optional<int> parseWith(std::vector<std::string> words, ServiceArgs& args) {
  CLI::App app{"test", "lcdr-test"};
  addServiceOptions(app, args);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  return parse(app, static_cast<int>(argv.size()), argv.data(), args);
}

TEST(ServiceArgs, ParsesTheCommonOptions) {
  ServiceArgs args{"default.yaml", "", "controller"};
  EXPECT_FALSE(parseWith({"lcdr-test", "--config", "x.yaml", "--lcm-url", "memq://"}, args).has_value());
  EXPECT_EQ(args.config_path, "x.yaml");
  EXPECT_EQ(args.lcm_url, "memq://");
  EXPECT_EQ(args.name, "controller");
}

TEST(ServiceArgs, ExitCodes) {
  ServiceArgs args{"default.yaml", "", "controller"};
  EXPECT_EQ(parseWith({"lcdr-test", "--help"}, args), 0);
  EXPECT_EQ(parseWith({"lcdr-test", "--bogus"}, args), kExitUsage);
  EXPECT_EQ(parseWith({"lcdr-test", "--name", ""}, args), kExitUsage);
}

TEST(ServiceArgs, ConfigErrorsAreReported) {
  EXPECT_FALSE(loadConfigOrReport("lcdr-test", "/nonexistent.yaml").has_value());
  EXPECT_TRUE(loadConfigOrReport("lcdr-test", LCDR_DEFAULT_CONFIG).has_value());
}

}  // namespace
}  // namespace lcdr::cli
