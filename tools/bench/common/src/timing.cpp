#include "lcdr/bench/timing.h"

#include <algorithm>
#include <chrono>
#include <cstddef>

namespace lcdr::bench {

double percentile(std::vector<double>& samples, double fraction) {
  const auto k = static_cast<std::size_t>(fraction * static_cast<double>(samples.size() - 1));
  std::nth_element(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(k),
                   samples.end());
  return samples[k];
}

double clockOverheadNs() {
  using Clock = std::chrono::steady_clock;
  std::vector<double> samples(100000);
  for (double& s : samples) {
    const auto t0 = Clock::now();
    const auto t1 = Clock::now();
    s = std::chrono::duration<double, std::nano>(t1 - t0).count();
  }
  return percentile(samples, 0.5);
}

Timing summarise(std::vector<double>& samples) {
  Timing timing;
  double sum = 0.0;
  for (double s : samples) sum += s;
  timing.mean_ns = sum / static_cast<double>(samples.size());
  timing.p99_ns = percentile(samples, 0.99);
  timing.p90_ns = percentile(samples, 0.90);
  timing.median_ns = percentile(samples, 0.5);
  return timing;
}

}  // namespace lcdr::bench
