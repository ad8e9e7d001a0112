// libs/report: strings from the bus reach report.md and plots.gp only escaped, and the
// report's first line is the verdict.
#include <gtest/gtest.h>

#include "lcdr/report/report.h"

namespace lcdr::report {
namespace {

TEST(Report, MarkdownTextCannotBreakTheTableOrInjectMarkup) {
  EXPECT_EQ(markdownText("paper circle"), "paper circle");
  const std::string md = markdownText("a|b\n# x ![i](http://e/) <script> `c` *d* _e_");
  EXPECT_EQ(md.find('\n'), std::string::npos);
  EXPECT_EQ(md.find("<script>"), std::string::npos);
  EXPECT_NE(md.find("&lt;script&gt;"), std::string::npos);
  EXPECT_NE(md.find("a\\|b"), std::string::npos);
  EXPECT_NE(md.find("\\!\\[i\\]\\(http://e/\\)"), std::string::npos) << md;
  EXPECT_NE(md.find("\\`c\\`"), std::string::npos);
  EXPECT_EQ(markdownText("x\\y"), "x\\\\y");
}

TEST(Report, GnuplotTextKeepsOnlySafeCharacters) {
  const std::string g = gnuplotText("x'; system('touch /tmp/p'); `id` \"\n");
  EXPECT_EQ(g.find('\''), std::string::npos) << g;
  EXPECT_EQ(g.find('`'), std::string::npos) << g;
  EXPECT_EQ(g.find('"'), std::string::npos) << g;
  EXPECT_EQ(g.find('\n'), std::string::npos) << g;
  EXPECT_EQ(g.find(';'), std::string::npos) << g;
  EXPECT_EQ(gnuplotText("paper_circle"), "paper\\_circle");   // enhanced mode: '_' literal
  EXPECT_LE(gnuplotText(std::string(500, 'a')).size(), 80u);
}

TEST(Report, TheFirstLineIsTheVerdict) {
  runlog::Analysis a;
  a.scenario = "s";
  a.metrics.mission_completed = false;
  a.metrics.failures = {"the controller was in HOLD at t = 3.400 s", "cable 2 went slack"};
  const std::string md = markdown(a, {});
  const std::string first = md.substr(md.find("\n\n") + 2, md.find('\n', md.find("\n\n") + 2) - md.find("\n\n") - 2);
  EXPECT_EQ(first, "**FAILED: the mission was not completed: the controller was in HOLD at t = 3\\.400 s \\(and 1 more\\)**");
  a.metrics.mission_completed = true;
  a.metrics.failures.clear();
  EXPECT_NE(markdown(a, {}).find("**PASSED: the mission was completed**"), std::string::npos);
  EXPECT_NE(markdown(a, {}).find("actuator-side latency | not measured"), std::string::npos);
}

}  // namespace
}  // namespace lcdr::report
