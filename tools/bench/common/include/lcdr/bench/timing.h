#pragma once
// Statistics of individually timed operations (steady_clock samples, in ns).
#include <vector>

namespace lcdr::bench {

struct Timing {
  double median_ns = 0.0;
  double mean_ns = 0.0;
  double p90_ns = 0.0;
  double p99_ns = 0.0;
};

/// The sample at `fraction` (0..1) of the sorted samples (lower index, no interpolation).
/// Reorders `samples` (std::nth_element).
double percentile(std::vector<double>& samples, double fraction);

/// Median cost of one steady_clock::now() pair, to subtract from every sample.
double clockOverheadNs();

/// Mean, p99, p90 and median of non-empty `samples` (which it reorders).
Timing summarise(std::vector<double>& samples);

}  // namespace lcdr::bench
