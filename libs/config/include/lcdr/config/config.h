// The LCDR configuration: one YAML file (config/lcdr.yaml) that every process reads.
//
// Loading validates everything: a missing, malformed or out-of-range value, or an
// unknown key, throws ConfigError with a message naming the key path, the value and
// what would be valid, e.g. "robot.mass_kg must be > 0, got -2".
//
// Indices: the YAML file counts cables and winches from 1 like the paper; in C++
// everything is 0-based (CableConfig::winch is 0-based).
#pragma once

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lcdr::config {

/// The platform is ~0.2 m across (attachment points within ~0.1 m of M): a centre of mass
/// further than this from M is a wrong config or message, not a tool on the platform [m].
inline constexpr double kMaxComOffsetM = 0.05;
/// The largest cable compliance scale c = EA_model / EA_true a config or message may state.
inline constexpr double kMaxComplianceScale = 100.0;

/// A set-up error in a configuration file (bad key, value or structure).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CableConfig {
  std::string name;
  Eigen::Vector3d p_OA;   ///< base anchor a_k, measured from O, in {O} [m]
  Eigen::Vector3d p_MB;   ///< platform attachment b_k, measured from M, in {m} [m]
  int winch = 0;          ///< 0-based index of the winch that winds this cable
  /// delta_k: this cable's length minus its winch's length (docs/model.md §15), given
  /// explicitly (robot.cables[k].length_offset_m); else RobotModel derives it so that the
  /// platform is level at RobotConfig::p_level. Never set for a winch's first cable (0).
  bool has_length_offset = false;
  double length_offset_m = 0.0;
};

struct WinchConfig {
  std::string name;
  double drum_radius_m = 0.0;
  double drum_inertia_kgm2 = 0.0;   ///< motor shaft + drum
  double drum_damping_nms = 0.0;    ///< viscous damping [N m s / rad]
  int encoder_counts_per_rev = 0;   ///< counts per drum revolution
  /// The winch's length reading minus its true cable length (the encoder's zero error, as
  /// lcdr-calibrate measures it); the estimator subtracts it. Optional key, 0 when absent.
  double length_offset_m = 0.0;
};

struct RobotConfig {
  std::string name;
  double mass_kg = 0.0;
  Eigen::Vector3d inertia_kgm2 = Eigen::Vector3d::Zero();   ///< Ixx, Iyy, Izz about the CoM, in {m}
  Eigen::Vector3d p_MG = Eigen::Vector3d::Zero();           ///< r_g: centre of mass from M, in {m} [m]
  double com_uncertainty_m = 0.0;   ///< how far the true centre of mass may be from r_g [m]
  Eigen::Vector3d gravity_mps2 = Eigen::Vector3d::Zero();   ///< g in {O}
  std::vector<CableConfig> cables;
  std::vector<WinchConfig> winches;
  std::array<int, 3> fk_winches{};   ///< 0-based winches used by the closed-form FK
  /// Where the platform is level (R_OM = I) when a drum's cables are not an exact
  /// parallelogram (docs/model.md §15): robot.level_position_m, by default the centre of the
  /// workspace box (limits.workspace_*_m).
  /// (The LCDR box's centre here; the loader always sets it.)
  Eigen::Vector3d p_level = Eigen::Vector3d(0.0, 0.0, -0.475);
  bool has_level_position = false;   ///< robot.level_position_m was given
  double cable_axial_stiffness_n = 0.0;   ///< EA [N]; stiffness of a cable of length L is EA/L
  double cable_damping_ratio = 0.0;       ///< fraction of critical damping
};

struct LimitsConfig {
  double t_min_n = 0.0;
  double t_max_n = 0.0;
  Eigen::Vector3d workspace_min_m = Eigen::Vector3d::Zero();   ///< box for M, in {O}
  Eigen::Vector3d workspace_max_m = Eigen::Vector3d::Zero();
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
  double tension_margin_n = 0.0;
};

struct ControlConfig {
  Eigen::Vector3d kp = Eigen::Vector3d::Zero();   ///< [1/s^2], Eq. 19
  Eigen::Vector3d kd = Eigen::Vector3d::Zero();   ///< [1/s]
  Eigen::Vector3d ki = Eigen::Vector3d::Zero();   ///< [1/s^3]
  double integrator_limit_ms = 0.0;               ///< clamp of |int E dt| per axis [m s]
  // Riding through a late, silent or LOST estimator (docs/architecture.md, "Safety chain").
  double estimate_wait_ms = 0.0;      ///< wall time a sample waits for its estimate before own kinematics answer it
  double fallback_max_s = 0.0;        ///< longest stretch on own kinematics before a fault stop
  double extrapolate_max_ms = 0.0;    ///< no usable sample either: extrapolate this long, then a fault stop
  double max_setpoint_jump_m = 0.0;   ///< a trajectory whose setpoint now is further from the current one is refused
  double actuation_delay_ms = 0.0;    ///< from a sample to the middle of its command's application (compensated)
  /// Cut-off of the first-order low-pass on Eq. 19's feedback, Kd Ed + Kp E [Hz]; 0 = none
  /// (docs/model.md §6, "The feedback's low-pass").
  double feedback_lowpass_hz = 0.0;
};

struct RatesConfig {
  double control_rate_hz = 0.0;
  double physics_rate_hz = 0.0;
  double heartbeat_rate_hz = 0.0;
};

/// The actuator layer's contract (libs/actuator), the same for the simulator and the drive
/// gateway: section `actuator:`, required.
struct ActuatorConfig {
  double watchdog_ms = 0.0;            ///< no valid CABLE_CMD this long: hold the last safe tensions ...
  double hold_grace_ms = 0.0;          ///< ... this much longer, then the latched safe stop
  double stop_bandwidth_radps = 0.0;   ///< safe stop: critically damped return to the stop point
  double stop_jerk_mps3 = 0.0;         ///< safe stop: how fast its deceleration may build up
};

enum class CableModel { kIdeal, kElastic };

/// A simulated encoder fault on one winch (sim.encoder_fault, optional; docs/architecture.md,
/// "Safety chain"). From sim time at_s, for duration_s (0: until the end of the run):
///   stuck  the reading freezes at its value at at_s (and the speed measured from it reads 0);
///   jump   the reading is offset by offset_m.
/// Afterwards the encoder reads true again. Sim time, not mission time, so that the same
/// config faults the same step in every run.
struct EncoderFault {
  enum class Kind { kStuck, kJump };
  Kind kind = Kind::kStuck;
  int winch = 0;              ///< 0-based (1-based in the YAML, as robot.cables[*].winch)
  double at_s = 0.0;          ///< sim time it begins [s], >= 0
  double duration_s = 0.0;    ///< > 0, or 0: until the end of the run [s]
  double offset_m = 0.0;      ///< jump only: the step in the reading [m], non-zero
};

const char* toString(EncoderFault::Kind kind);

/// Physics simulator settings (sim/): cable model and sensor imperfections.
struct SimConfig {
  CableModel cable_model = CableModel::kIdeal;
  bool quantize_encoders = true;        ///< encoder lengths in whole counts
  double encoder_noise_counts = 0.0;    ///< std dev of Gaussian encoder noise [counts]
  double speed_noise_mps = 0.0;         ///< std dev of the cable speed measurement
  double tension_noise_n = 0.0;         ///< std dev of the winch tension measurement
  int seed = 1;                         ///< noise generator seed
  double lockstep_timeout_ms = 0.0;     ///< lockstep: wait this long for step k's CABLE_CMD
  /// Actuator delay beyond the chain's own: a command applies this much later (whole control
  /// periods; physics::PlatformSim checks that against rates.control_rate_hz) [ms].
  double extra_delay_ms = 0.0;
  /// Per winch: the simulated encoder reads its length plus this [m] (a robot that differs
  /// from its config, for calibration tests). Optional key; zeros when absent.
  std::vector<double> encoder_zero_offset_m;
  /// Optional key: one faulty encoder (EncoderFault); none when absent.
  std::optional<EncoderFault> encoder_fault;
};

const char* toString(CableModel model);

/// Pose estimator settings (services/estimator).
struct EstimatorConfig {
  double encoder_sigma_counts = 0.0;    ///< std dev of an encoder reading [counts] (quantisation: 1/sqrt(12))
  double robust_loss_scale = 0.0;       ///< Cauchy loss scale, in units of the encoder sigma
  int max_iterations = 0;               ///< Ceres iterations per update
  double fault_threshold_sigma = 0.0;   ///< a winch whose residual exceeds this many sigma is excluded
  // The velocity filter (docs/model.md §10, step 6): driven by the acceleration of the
  // measured tensions; what they leave unexplained is a random walk.
  double tension_sigma_n = 0.0;         ///< std dev of a winch's tension measurement [N] (>= 0)
  double disturbance_walk_mps2_per_sqrt_s = 0.0;   ///< random walk of the unexplained acceleration (> 0)
  /// The input's fast part comes from the tension setpoints the sample carries, its slow part
  /// from the measured tensions: their difference is low-passed with this time constant [s]
  /// (in [0, 10]; 0: the measured tensions alone).
  double tension_blend_tau_s = 0.0;
  bool compensate_stretch = true;       ///< add T L / EA to encoder lengths (elastic cables)
  bool compensate_tilt = true;          ///< with compensate_stretch: remove the tilt's length change
  double model_sigma_m = 0.0;           ///< unmodelled length error per winch, added in quadrature [m]
  double elastic_model_sigma_m = 0.0;   ///< model_sigma_m for elastic cables (the platform tilts) [m]
  // Online identification of the cable compliance scale c = EA_model / EA_true (with
  // compensate_stretch; docs/model.md §10, "Compliance identification").
  bool identify_compliance = true;          ///< estimate c from the redundant winches
  double compliance_scale_min = 0.3;        ///< c is kept within [min, max]; min <= 1 <= max
  double compliance_scale_max = 3.0;
  double compliance_prior_sigma = 0.5;      ///< std dev of c = 1 at start-up (> 0)
  double compliance_walk_per_sqrt_s = 0.01; ///< random walk of c [1/sqrt(s)] (>= 0)
  double compliance_noise_m = 2e-5;         ///< residual noise per winch the identification assumes [m] (> 0)
  // With identify_compliance and robot.com_uncertainty_m > 0: the centre of mass's x, y offset
  // from robot.p_MG, within that radius; two more states of the same filter (docs/model.md §10,
  // "Centre of mass").
  bool identify_com_offset = true;
};

/// Trajectory planner settings (services/planner).
struct PlannerConfig {
  double check_step_s = 0.0;          ///< path check sample interval [s]
  double segment_s = 0.0;             ///< piecewise-polynomial segment length for non-polynomial paths [s]
  double max_duration_s = 0.0;        ///< longest mission accepted [s]
  int max_waypoints = 0;
};

/// CiA 402 servo drives on CANopen, one per winch (libs/drive_gateway, the simulator's
/// emulated drives). Optional section `drives:`; present = false when it is absent.
struct DrivesConfig {
  bool present = false;
  std::vector<int> node_ids;               ///< CANopen node id of winch i's drive, 1..127, unique
  double gear_ratio = 1.0;                 ///< motor turns per drum turn
  double rated_torque_nm = 0.0;            ///< 0x6076, the unit of 0x6071/0x6077 (per mille)
  std::vector<double> zero_offset_counts;  ///< per winch: position actual 0x6064 at zero cable length
  double sdo_timeout_ms = 0.0;             ///< per SDO transfer at start-up
  double boot_timeout_ms = 0.0;            ///< wait this long for every drive's first heartbeat
  double heartbeat_producer_ms = 0.0;      ///< written to each drive's 0x1017
  double heartbeat_timeout_ms = 0.0;       ///< heartbeat consumer: no heartbeat this long -> fault
  int tpdo_timeout_cycles = 0;             ///< SYNC cycles without a drive's TPDOs -> fault
  double sync_timeout_ms = 0.0;            ///< emulated drives: no SYNC this long -> drive fault
  int rpdo_transmission_type = 1;          ///< RPDO1 0x1400:02: 1 synchronous, 255 event-driven (CiA 301)
};

/// DDS-Security profile of the DDS bridge (Fast DDS builtin plugins: PKI-DH authentication,
/// Access-Permissions access control, AES-GCM-GMAC crypto). Paths are absolute, or relative
/// to the directory of the config file; all empty = security off.
struct DdsSecurityConfig {
  std::string identity_ca;            ///< CA certificate (PEM) that signs every participant's identity
  std::string identity_certificate;   ///< this participant's certificate (PEM)
  std::string private_key;            ///< this participant's private key (PEM)
  std::string permissions_ca;         ///< CA certificate that signed governance and permissions
  std::string governance;             ///< signed governance document (S/MIME, .p7s)
  std::string permissions;            ///< signed permissions document (S/MIME, .p7s)
  bool enabled() const { return !identity_ca.empty(); }
};

/// The DDS bridge (services/dds_bridge, lcdr-dds-bridge). The `dds:` section is optional;
/// these are the defaults.
struct DdsConfig {
  int domain_id = 0;                  ///< DDS domain, 0..232 (--domain overrides)
  /// IPv4 addresses UDPv4 is bound to (loopback for this host's supervisors, plus a LAN address
  /// for other hosts'); each also gets a discovery locator.
  std::vector<std::string> interfaces{"127.0.0.1"};
  std::vector<std::string> initial_peers{"127.0.0.1"};   ///< unicast discovery peers (IPv4)
  bool shared_memory = true;          ///< also the shared-memory transport (same host)
  double state_rate_hz = 50.0;        ///< lcdr/state and rt/lcdr/position rate
  double health_rate_hz = 10.0;       ///< lcdr/health rate
  double deadline_ms = 200.0;         ///< offered deadline of lcdr/state and lcdr/health
  double stale_ms = 100.0;            ///< an input older than this is reported stale, not repeated
  double heartbeat_timeout_ms = 500.0;   ///< a process without HEARTBEAT this long is SILENT
  double ack_timeout_ms = 2000.0;     ///< wait for the planner's / controller's answer
  double max_commands_per_s = 20.0;   ///< commands rate limit (token bucket rate)
  int command_burst = 10;             ///< token bucket size
  DdsSecurityConfig security;
};

struct LcdrConfig {
  std::string source;   ///< where it was loaded from (file path or "<string>")
  RobotConfig robot;
  LimitsConfig limits;
  ControlConfig control;
  RatesConfig rates;
  ActuatorConfig actuator;
  SimConfig sim;
  EstimatorConfig estimator;
  PlannerConfig planner;
  DrivesConfig drives;
  DdsConfig dds;
};

/// Loads and validates a config file. Throws ConfigError (also for an unreadable file).
LcdrConfig loadConfig(const std::string& path);

/// The dds: section of a file that has only that section (what a supervisor host needs), or of a
/// whole config file (validated whole). Throws ConfigError.
DdsConfig loadDdsConfig(const std::string& path);

/// Sets what the encoders of `model` measure, for every reader of cable lengths (the
/// estimator, the controller's own kinematics, lcdr-replay): ideal cables read the geometric
/// length (no stretch compensation); elastic cables read the unstretched pay-out (compensate
/// T L / EA, model::geometricLength, with the elastic model's larger unmodelled error).
void applyCableModel(LcdrConfig& config, CableModel model);

/// Parses and validates YAML text; `source` names it in error messages.
LcdrConfig parseConfig(const std::string& yaml_text, const std::string& source = "<string>");

/// An encoder fault as YAML text (one flow map, the schema of sim.encoder_fault), for anything
/// that writes one into a config (lcdr-run, from a scenario's encoder_fault).
std::string encoderFaultYaml(const EncoderFault& fault);

/// An encoder fault given as YAML text (a flow or block map, the schema of sim.encoder_fault),
/// checked for a robot of `num_winches` winches; `key` names it in the messages (e.g. a
/// scenario's "encoder_fault"). Throws ConfigError. The rule sim.encoder_fault is read by.
EncoderFault parseEncoderFault(const std::string& yaml_text, const std::string& key, std::size_t num_winches);

/// `yaml_text` (a whole config) with sim.encoder_fault set to `fault` and without its dds:
/// section: the config of a simulator that is to fault that encoder (the simulator has no DDS,
/// and the section's relative paths would not resolve from another directory). Validated
/// (parseConfig) before it is returned; throws ConfigError.
std::string simConfigWithEncoderFault(const std::string& yaml_text, const EncoderFault& fault,
                                      const std::string& source);

}  // namespace lcdr::config
