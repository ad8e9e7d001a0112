// lcdr-run's view of the sim time, from untrusted bus data. Only SIM_TRUTH, which the
// simulator alone publishes (in sim and HIL deployments alike), is taken as the clock;
// CABLE_STATE never is (a drive gateway or anything on the bus may publish it). A sample is
// adopted only if it is plausible (9 cables, a finite position inside a generous box, finite
// non-negative tensions) and in time with the clock so far:
//   - the first one at most max_first_utime (lcdr-run starts the simulator itself, so its
//     clock starts near 0);
//   - then monotonic (an older time is rejected, an equal one is a harmless repeat), and never further ahead
//     of the last adopted time than slack_us + max_rate times the wall time since: a lockstep
//     simulator runs a few times faster than real time, never 50 times.
// Everything else is rejected and counted. A hostile sender can still move the clock forward
// at the rate limit, never to 9e12 s.
#pragma once

#include <cstdint>

#include "lcdr/sim_truth_t.hpp"

namespace lcdr::experiment {

class SimClock {
 public:
  struct Limits {
    std::int64_t max_first_utime = 60'000'000;   ///< [us]
    double max_rate = 50.0;                      ///< sim seconds per wall second, at most
    std::int64_t slack_us = 200'000;             ///< [us] allowed on top of the rate
    double box_m = 5.0;                          ///< |x|, |y|, |z| of a plausible position [m]
  };

  SimClock() = default;
  explicit SimClock(const Limits& limits) : limits_(limits) {}

  /// Offers a received SIM_TRUTH at monotonic wall time `wall_s`. Returns true if its utime is
  /// now the clock (or repeats it), false if it was rejected (counted).
  bool offer(const sim_truth_t& truth, double wall_s);

  /// The sim time [us], -1 before the first adopted sample.
  std::int64_t now() const { return now_; }
  std::int64_t rejected() const { return rejected_; }

 private:
  Limits limits_;
  std::int64_t now_ = -1;
  double wall_at_now_ = 0.0;
  std::int64_t rejected_ = 0;
};

}  // namespace lcdr::experiment
