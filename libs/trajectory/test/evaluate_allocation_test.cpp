// PiecewisePolynomial::evaluate() runs in the 1 kHz control loop: check that it allocates
// nothing (and print its time). This binary links lcdr::test_allocations, whose counting
// operator new replaces the global one; the count is only taken around the loop under test.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "lcdr/testing/allocation_counter.h"
#include "lcdr/trajectory/circle.h"
#include "lcdr/trajectory/piecewise_polynomial.h"


namespace lcdr::trajectory {
namespace {

std::string formatG(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

TEST(EvaluateRealTime, AllocatesNothing) {
  const CircleTrajectory circle = paperCircle();
  // 1 ms segments: 5000 of them, more than the 10 ms the planner would use.
  const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(
      [&](double t) { return circle.evaluate(t); }, circle.duration_s(), 0.001);

  // Sample at 1 kHz-like steps over more than the trajectory (before, during, after).
  constexpr int kCalls = 200000;
  double checksum = 0.0;
  const std::int64_t before = testing::allocations();
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCalls; ++i) {
    const double t = -0.5 + 6.0 * i / kCalls;
    const Sample s = pp.evaluate(t);
    checksum += s.p_OM.x() + s.v_OM.y() + s.a_OM.z();
  }
  const auto stop = std::chrono::steady_clock::now();
  const std::int64_t after = testing::allocations();
  EXPECT_EQ(after - before, 0) << "evaluate() allocated";
  EXPECT_TRUE(std::isfinite(checksum));

  const double ns_per_call =
      std::chrono::duration<double, std::nano>(stop - start).count() / kCalls;
  RecordProperty("evaluate_ns_per_call", formatG(ns_per_call));
  // Printed, not asserted (a loaded machine must not fail the test): a 1 kHz loop has 1e6 ns
  // per step for estimation, control and the tension QP; evaluate() takes ~100 ns.
  std::printf("PiecewisePolynomial::evaluate: %.0f ns per call (%d calls)\n", ns_per_call, kCalls);

  // The counter counts at all (a direct call, which unlike a new-expression the compiler may
  // not elide).
  EXPECT_TRUE(testing::counterWorks());
}

}  // namespace
}  // namespace lcdr::trajectory
