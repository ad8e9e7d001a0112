#include "lcdr/cli/args.h"

#include <cmath>

#include <gtest/gtest.h>

namespace lcdr::cli {
namespace {

void expectError(const std::string& text, int count, const std::string& part) {
  try {
    parseNumberList(text, count, "--pos", "X,Y,Z");
    FAIL() << "accepted " << text;
  } catch (const ArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("--pos", 0), 0u) << e.what();
  }
}

TEST(Args, ParsesCommaSeparatedNumbers) {
  EXPECT_EQ(parseVector3("0, 0,-0.4", "--pos"), Eigen::Vector3d(0, 0, -0.4));
  EXPECT_EQ(parseNumberList("1e-3,2", 2, "--x", "A,B"), (std::vector<double>{1e-3, 2}));
  EXPECT_DOUBLE_EQ(parseNumber(" 2.5 ", "--z"), 2.5);
}

TEST(Args, RejectsWhatIsNotExactlyTheRightNumbers) {
  expectError("0,0", 3, "got 2 values");
  expectError("0,0,0,0", 3, "got 4 values");
  expectError("a,b,c", 3, "\"a\" is not a number");
  expectError("1.5m,0,0", 3, "\"1.5m\" is not a number");
  expectError("0,,0", 3, "empty value");
  expectError("nan,0,0", 3, "NaN is not allowed");
  expectError("inf,0,0", 3, "not finite");
  expectError("1e999,0,0", 3, "overflows");
  expectError("", 3, "empty string");
  EXPECT_THROW(parseNumber("1,2", "--z"), ArgumentError);
}

TEST(Args, RequireFinite) {
  EXPECT_EQ(requireFinite(3.0, "--duration", 0.0), 3.0);
  EXPECT_THROW(requireFinite(-1.0, "--duration", 0.0), ArgumentError);
  EXPECT_THROW(requireFinite(std::nan(""), "--duration", 0.0), ArgumentError);
  try {
    requireFinite(-1.0, "--duration", 0.0);
  } catch (const ArgumentError& e) {
    EXPECT_STREQ(e.what(), "--duration must be a finite number >= 0, got -1");
  }
}

}  // namespace
}  // namespace lcdr::cli
