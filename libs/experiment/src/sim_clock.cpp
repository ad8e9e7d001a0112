#include "lcdr/experiment/sim_clock.h"

#include <cmath>

namespace lcdr::experiment {

bool SimClock::offer(const sim_truth_t& t, double wall_s) {
  bool plausible = t.num_cables == 9 && static_cast<int>(t.tension_n.size()) == 9 && std::isfinite(wall_s);
  for (int i = 0; i < 3 && plausible; ++i)
    plausible = std::isfinite(t.position_m[i]) && std::fabs(t.position_m[i]) <= limits_.box_m;
  for (double v : t.tension_n) plausible = plausible && std::isfinite(v) && v >= 0.0;
  if (plausible) {
    if (now_ < 0) {
      plausible = t.utime >= 0 && t.utime <= limits_.max_first_utime;
    } else if (t.utime == now_) {
      return true;   // a repeat: not news, not a jump either
    } else if (t.utime < now_) {
      plausible = false;   // the clock never goes back
    } else {
      const double ahead_limit = static_cast<double>(limits_.slack_us) + limits_.max_rate * (wall_s - wall_at_now_) * 1e6;
      plausible = static_cast<double>(t.utime - now_) <= ahead_limit;
    }
  }
  if (!plausible) {
    ++rejected_;
    return false;
  }
  now_ = t.utime;
  wall_at_now_ = wall_s;
  return true;
}

}  // namespace lcdr::experiment
