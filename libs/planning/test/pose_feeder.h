// Test support for the planner's process tests: a thread that plays the estimator, publishing
// POSE_ESTIMATE at ~200 Hz of wall time with a sensor clock that runs `rate` times faster than the
// wall clock (so a 5 s circle completes in 5 / rate s of test time).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/channels.h"
#include "lcdr/pose_estimate_t.hpp"

namespace lcdr::planning::test {

class PoseFeeder {
 public:
  PoseFeeder(const std::string& url, double rate, std::int64_t start_utime = 1000000)
      : lcm_(url), rate_(rate), start_utime_(start_utime) {
    thread_ = std::thread([this] { loop(); });
  }
  ~PoseFeeder() {
    stop_ = true;
    thread_.join();
  }
  PoseFeeder(const PoseFeeder&) = delete;
  PoseFeeder& operator=(const PoseFeeder&) = delete;

  /// The sensor time of the latest estimate sent [us].
  std::int64_t latest() const { return latest_.load(); }

 private:
  void loop() {
    const auto t0 = std::chrono::steady_clock::now();
    std::int64_t seq = 0;
    while (!stop_) {
      const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      pose_estimate_t m{};
      m.seq = seq++;
      m.sensor_utime = m.utime = start_utime_ + static_cast<std::int64_t>(wall_s * rate_ * 1e6);
      m.position_m[2] = -0.4;
      m.health = pose_estimate_t::HEALTH_OK;
      m.excluded_winch = -1;
      m.num_winches = 6;
      m.residual_m.assign(6, 0.0);
      lcm_.publish(channels::POSE_ESTIMATE, &m);
      latest_ = m.sensor_utime;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  lcm::LCM lcm_;
  double rate_;
  std::int64_t start_utime_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> latest_{0};
  std::thread thread_;
};

}  // namespace lcdr::planning::test
