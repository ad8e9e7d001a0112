// A scenario (config/scenarios/*.yaml): what lcdr-run does in one experiment. The
// simulator set-up, a settle time, one mission, an optional disturbance, and the
// time to keep running after the mission ends.
//
//   name: paper_disturbance
//   description: "..."
//   cable_model: ideal            # ideal | elastic
//   start_pos_m: [0, 0, -0.4]
//   settle_s: 0.3                 # sim time before the mission is sent
//   after_s: 0.5                  # sim time after the trajectory ends
//   mission:
//     kind: circle                # circle | move_to | waypoints
//     center_m: [-0.1, 0, -0.4]   # circle
//     radius_m: 0.1
//     duration_s: 5.0
//     target_m: [..]              # move_to
//     waypoints_m: [[..], [..]]   # waypoints
//     max_speed_mps: 0            # 0 = the configured limit
//   disturbance:                  # optional
//     at_beta_rad: 1.5707963      # circle: when the circle angle reaches this ...
//     at_s: 1.8                   # ... or this long after the trajectory starts
//     force_n: [20, 0, 0]         # in {O}; the amplitude and direction are parameters
//     duration_s: 0               # 0 = a step (until the end of the run)
//   process_faults:               # optional: [{process: estimator, action: stop, at_s: 2, duration_s: 0.2}]
//   encoder_fault:                # optional: one faulty encoder in the simulator, the schema of
//     winch: 2                    #   sim.encoder_fault (config/lcdr.yaml; at_s is sim time, not
//     kind: stuck                 #   mission time); lcdr-run gives the simulator a config with
//     at_s: 2.5                   #   it (DIR/sim-config.yaml)
//     duration_s: 0
//   config: other.yaml            # optional robot config (relative to this file), else the default
//
// Every key is validated with a message naming it (as the robot config is).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/mission_request_t.hpp"

namespace lcdr::scenario {

struct Mission {
  enum class Kind { kCircle, kMoveTo, kWaypoints } kind = Kind::kCircle;
  Eigen::Vector3d center_m = Eigen::Vector3d(-0.1, 0.0, -0.4);
  double radius_m = 0.1;
  double duration_s = 5.0;
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> waypoints_m;
  double max_speed_mps = 0.0;
};

struct Disturbance {
  std::optional<double> at_beta_rad;   ///< circle only
  std::optional<double> at_s;          ///< after the trajectory start
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  double duration_s = 0.0;             ///< 0 = step until the end
};

/// A fault done to a process of the deployment while the mission runs (fault-injection tests):
/// `stop` sends SIGSTOP and, after duration_s of wall time, SIGCONT; `kill` sends SIGKILL.
/// The process is found by its name on HEARTBEAT, on this host.
struct ProcessFault {
  enum class Action { kStop, kKill };
  std::string process;
  Action action = Action::kStop;
  double at_s = 0.0;         ///< after the trajectory start [s of sim time]
  double duration_s = 0.0;   ///< stop: how long [s of wall time]
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;   ///< file it was loaded from
  config::CableModel cable_model = config::CableModel::kIdeal;
  Eigen::Vector3d start_pos_m = Eigen::Vector3d(0.0, 0.0, -0.4);
  double settle_s = 0.3;
  double after_s = 0.5;
  Mission mission;
  std::optional<Disturbance> disturbance;
  std::vector<ProcessFault> process_faults;
  std::optional<config::EncoderFault> encoder_fault;   ///< for the simulator's sim.encoder_fault
  std::string config_path;   ///< absolute, or empty for the default
};

/// Loads and validates; throws config::ConfigError naming the key.
Scenario loadScenario(const std::string& path);

/// Time after the circle's start at which its angle beta(t) = 2 pi s(t / T) reaches
/// beta (Eq. 23), by bisection on the monotonic quintic.
double circleTimeAtBeta(double beta_rad, double duration_s);

/// The mission as the MISSION_REQUEST a runner sends (lcdr-run, the in-process composition):
/// every field of the mission, `request_id`; utime and seq are the sender's to set.
mission_request_t missionMessage(const Mission& m, std::int64_t request_id);

}  // namespace lcdr::scenario
