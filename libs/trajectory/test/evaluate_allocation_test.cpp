// PiecewisePolynomial::evaluate() runs in the 1 kHz control loop: check that it allocates
// nothing and is fast. The global operator new/delete of this test binary are replaced by
// counting versions; the count is only taken around the loop under test.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "lcdr/trajectory/circle.h"
#include "lcdr/trajectory/piecewise_polynomial.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace lcdr::trajectory {
namespace {

std::string formatG(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

TEST(EvaluateRealTime, AllocatesNothingAndIsFast) {
  const CircleTrajectory circle = paperCircle();
  // 1 ms segments: 5000 of them, more than the 10 ms the planner would use.
  const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(
      [&](double t) { return circle.evaluate(t); }, circle.duration_s(), 0.001);

  // Sample at 1 kHz-like steps over more than the trajectory (before, during, after).
  constexpr int kCalls = 200000;
  double checksum = 0.0;
  const long before = g_allocations.load();
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCalls; ++i) {
    const double t = -0.5 + 6.0 * i / kCalls;
    const Sample s = pp.evaluate(t);
    checksum += s.p_OM.x() + s.v_OM.y() + s.a_OM.z();
  }
  const auto stop = std::chrono::steady_clock::now();
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "evaluate() allocated";
  EXPECT_TRUE(std::isfinite(checksum));

  const double ns_per_call =
      std::chrono::duration<double, std::nano>(stop - start).count() / kCalls;
  RecordProperty("evaluate_ns_per_call", formatG(ns_per_call));
  // Budget: a 1 kHz loop has 1e6 ns per step for estimation, control and the tension QP;
  // evaluate() should take ~100 ns. 10 us is a 100x margin for loaded CI machines and
  // debug builds, and still fails if it degenerated to a linear scan with allocation.
  EXPECT_LT(ns_per_call, 10000.0);

  // Sanity check that the counter works at all (a direct call, which unlike a
  // new-expression the compiler may not elide, kept alive through a volatile pointer).
  const long probe_before = g_allocations.load();
  void* volatile probe = ::operator new(16);
  EXPECT_GT(g_allocations.load(), probe_before);
  ::operator delete(probe);
}

}  // namespace
}  // namespace lcdr::trajectory
