#pragma once

// LCM channel names of the LCDR control stack, and the default LCM URL.
//
// Every process publishes and subscribes through these constants, never through string
// literals. One type per channel (the types are generated from lcmtypes/*.lcm into
// "lcdr/<type>.hpp"; see docs/architecture.md, "The LCM contract"):
//
//   channel            type                        publisher(s)               consumer(s) (subscribe() calls)
//   CABLE_STATE        lcdr::cable_state_t         simulator | drive gateway  estimator, controller (own kinematics,
//                                                                             sensor clock), lcdr-viewer
//   CABLE_CMD          lcdr::cable_cmd_t           controller                 simulator | drive gateway, lcdr-viewer
//   POSE_ESTIMATE      lcdr::pose_estimate_t       estimator                  controller, planner (its clock, start
//                                                                             position), DDS bridge, lcdr-viewer
//   TRAJECTORY         lcdr::trajectory_t          planner                    controller, lcdr-run, lcdr-viewer
//   MISSION_REQUEST    lcdr::mission_request_t     lcdr-mission, lcdr-run,    planner
//                                                  DDS bridge, lcdr-viewer
//   PLANNER_STATUS     lcdr::planner_status_t      planner                    lcdr-mission, lcdr-run, DDS bridge
//   CONTROL_MODE       lcdr::control_mode_t        lcdr-mission, DDS bridge,  controller, drive gateway
//                                                  lcdr-viewer
//   CONTROLLER_STATUS  lcdr::controller_status_t   controller                 planner, lcdr-mission, DDS bridge,
//                                                                             lcdr-viewer
//   SIM_TRUTH          lcdr::sim_truth_t           simulator                  lcdr-run, lcdr-viewer (tools only)
//   SIM_DISTURBANCE    lcdr::sim_disturbance_t     lcdr-run, tests            simulator
//   HEARTBEAT          lcdr::heartbeat_t           every process (10 Hz)      lcdr-launch, DDS bridge, lcdr-run,
//                                                                             lcdr-viewer
//   RUN_MARKER         lcdr::run_marker_t          lcdr-run                   the recording (lcdr-report, lcdr-replay)
//
// Every channel is also read by the recorder (lcm-logger, lcdr-record), lcdr-spy and, from a
// log, by lcdr::runlog (lcdr-run, lcdr-report) and lcdr-replay (which feeds CABLE_STATE,
// POSE_ESTIMATE, TRAJECTORY and CONTROL_MODE to the estimator's and controller's nodes).
//
// lcdr::trajectory_segment_t has no channel: it is the element type of trajectory_t.segments.
//
// The constants are const char* so that they pass straight to lcm::LCM::publish/subscribe.

namespace lcdr {

// Default LCM URL: loopback multicast with ttl=0, so no packet leaves the host unless a
// deployment asks for it. The deployment's URL comes from the environment variable
// LCM_DEFAULT_URL, which lcm::LCM() reads itself when constructed with no URL; this value is
// also LCM's own built-in fallback. Use it only where a URL must be spelled out (e.g. a
// --lcm-url option's default). Tests use "memq://" or their own port instead.
inline constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

namespace channels {

inline constexpr const char* CABLE_STATE = "CABLE_STATE";
inline constexpr const char* CABLE_CMD = "CABLE_CMD";
inline constexpr const char* POSE_ESTIMATE = "POSE_ESTIMATE";
inline constexpr const char* TRAJECTORY = "TRAJECTORY";
inline constexpr const char* MISSION_REQUEST = "MISSION_REQUEST";
inline constexpr const char* PLANNER_STATUS = "PLANNER_STATUS";
inline constexpr const char* CONTROL_MODE = "CONTROL_MODE";
inline constexpr const char* CONTROLLER_STATUS = "CONTROLLER_STATUS";
inline constexpr const char* SIM_TRUTH = "SIM_TRUTH";
inline constexpr const char* SIM_DISTURBANCE = "SIM_DISTURBANCE";
inline constexpr const char* HEARTBEAT = "HEARTBEAT";
inline constexpr const char* RUN_MARKER = "RUN_MARKER";

// Also reachable as lcdr::channels::kDefaultLcmUrl.
using lcdr::kDefaultLcmUrl;

}  // namespace channels
}  // namespace lcdr
