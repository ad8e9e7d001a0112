#include "lcdr/config/config.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include <arpa/inet.h>
#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

namespace lcdr::config {
namespace {

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  if (node.IsNull()) return "null";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size());
  return "a map";
}

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw ConfigError(key + " " + what);
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

// A map node with the path it was reached by; it remembers which keys were read
// so that unknown (misspelt) keys are reported instead of silently ignored.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path) : node_(node), path_(std::move(path)) {
    const std::string where = path_.empty() ? "the top level" : path_;
    if (!node_.IsDefined()) fail(where, "is missing (expected a map)");
    if (!node_.IsMap()) fail(where, "must be a map, got " + describe(node_));
  }

  std::string key(const std::string& name) const {
    return path_.empty() ? name : path_ + "." + name;
  }

  YAML::Node child(const std::string& name) {
    read_.insert(name);
    return node_[name];
  }

  YAML::Node required(const std::string& name) {
    YAML::Node n = child(name);
    if (!n.IsDefined() || n.IsNull()) fail(key(name), "is missing");
    return n;
  }

  double number(const std::string& name) { return toNumber(required(name), key(name)); }

  // A number checked by `ok`; `valid` says what is valid, for the message.
  double number(const std::string& name, const std::function<bool(double)>& ok,
                const std::string& valid) {
    const double v = number(name);
    if (!ok(v)) fail(key(name), "must be " + valid + ", got " + fmt(v));
    return v;
  }

  double positive(const std::string& name) {
    return number(name, [](double v) { return v > 0.0; }, "> 0");
  }

  double nonNegative(const std::string& name) {
    return number(name, [](double v) { return v >= 0.0; }, ">= 0");
  }

  int integer(const std::string& name, int min_value) {
    const YAML::Node n = required(name);
    const double v = toNumber(n, key(name));
    if (v != std::floor(v) || std::abs(v) > 1e9) {
      fail(key(name), "must be an integer, got " + describe(n));
    }
    if (v < min_value) {
      fail(key(name), "must be >= " + std::to_string(min_value) + ", got " + fmt(v));
    }
    return static_cast<int>(v);
  }

  bool boolean(const std::string& name) {
    const YAML::Node n = required(name);
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(key(name), "must be true or false, got " + describe(n));
    }
  }

  std::string string(const std::string& name) {
    const YAML::Node n = required(name);
    if (!n.IsScalar() || n.Scalar().empty()) {
      fail(key(name), "must be a non-empty string, got " + describe(n));
    }
    return n.Scalar();
  }

  Eigen::Vector3d vector3(const std::string& name) {
    const YAML::Node n = required(name);
    if (!n.IsSequence() || n.size() != 3) {
      fail(key(name), "must be a list of 3 numbers [x, y, z], got " + describe(n));
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = toNumber(n[i], key(name) + "[" + std::to_string(i) + "]");
    return v;
  }

  Eigen::Vector3d positiveVector3(const std::string& name) {
    const Eigen::Vector3d v = vector3(name);
    for (int i = 0; i < 3; ++i) {
      if (!(v[i] > 0.0)) {
        fail(key(name) + "[" + std::to_string(i) + "]", "must be > 0, got " + fmt(v[i]));
      }
    }
    return v;
  }

  // A list of exactly `count` numbers, each checked by `ok` (`valid` says what is valid).
  std::vector<double> numberList(const std::string& name, std::size_t count,
                                 const std::function<bool(double)>& ok, const std::string& valid) {
    const YAML::Node n = required(name);
    if (!n.IsSequence() || n.size() != count) {
      fail(key(name), "must be a list of " + std::to_string(count) + " numbers, got " + describe(n));
    }
    std::vector<double> v(count);
    for (std::size_t i = 0; i < count; ++i) {
      const std::string k = key(name) + "[" + std::to_string(i) + "]";
      v[i] = toNumber(n[i], k);
      if (!ok(v[i])) fail(k, "must be " + valid + ", got " + fmt(v[i]));
    }
    return v;
  }

  bool has(const std::string& name) const { return node_[name].IsDefined(); }

  // A key that moved to another section: refused with a message naming the new one.
  void moved(const std::string& name, const std::string& now_at) {
    if (!has(name)) return;
    read_.insert(name);
    fail(key(name), "is no longer read: set " + now_at + " instead (one set of keys for the actuator layer)");
  }

  void removed(const std::string& name, const std::string& why) {
    if (!has(name)) return;
    read_.insert(name);
    fail(key(name), "is no longer read: " + why);
  }

  // Throws on any key of the map that no reader asked for.
  void rejectUnknownKeys() const {
    for (const auto& kv : node_) {
      const std::string name = kv.first.as<std::string>();
      if (read_.count(name) == 0) {
        std::string known;
        for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
        fail(key(name), "is not a known key (known here: " + known + ")");
      }
    }
  }

  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }

 private:
  static double toNumber(const YAML::Node& n, const std::string& key) {
    if (!n.IsScalar()) fail(key, "must be a number, got " + describe(n));
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "must be a number, got " + describe(n));
    }
    if (!std::isfinite(v)) fail(key, "must be a finite number, got " + describe(n));
    return v;
  }

  YAML::Node node_;
  std::string path_;
  std::set<std::string> read_;
};

// A list of maps, e.g. robot.cables; calls `each(reader)` for every element.
void forEachMap(const YAML::Node& list, const std::string& key,
                const std::function<void(MapReader&)>& each) {
  if (!list.IsDefined() || list.IsNull()) fail(key, "is missing (expected a list)");
  if (!list.IsSequence() || list.size() == 0) {
    fail(key, "must be a non-empty list, got " + describe(list));
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    MapReader r(list[i], key + "[" + std::to_string(i) + "]");
    each(r);
    r.rejectUnknownKeys();
  }
}

// Encoder zero offsets above this are not an encoder zero but a wrong config [m].
constexpr double kMaxEncoderZeroOffsetM = 0.1;

// A drum's cables off an exact parallelogram (docs/model.md §15). The bounds keep the
// platform's rotation small (a few mrad per mm off) and the pair's rotation well posed.
constexpr double kMaxCableLengthOffsetM = 0.02;        // |delta_k|: a surveyed pair, not a design
constexpr double kMaxParallelogramErrorM = 0.01;       // |(a_k - b_k) - (a_k0 - b_k0)|
constexpr double kMinPairSpacingM = 0.005;             // anchors and attachments of a pair apart
// R_OM(p) over the workspace box: a pair 2 mm off turns the platform by up to ~0.09 rad at
// the box's top corners (short, flat upper cables), a few mrad on the paper's circle.
constexpr double kMaxPlatformRotationRad = 0.15;
constexpr double kMinPairConditioning = 1e-3;          // smallest / largest singular value

RobotConfig parseRobot(MapReader& r) {
  RobotConfig robot;
  robot.name = r.string("name");
  robot.mass_kg = r.positive("mass_kg");
  robot.inertia_kgm2 = r.positiveVector3("inertia_kgm2");
  robot.p_MG = r.vector3("com_offset_m");
  if (!(robot.p_MG.norm() <= kMaxComOffsetM)) {
    fail(r.key("com_offset_m"), "must have a length <= " + fmt(kMaxComOffsetM) + " m, got " + fmt(robot.p_MG.norm()));
  }
  // How far the true centre of mass may be from com_offset_m: the tension distribution keeps
  // the pair cables taut for any offset within it (docs/model.md §9, "Pair margins"). Up to the same bound.
  robot.com_uncertainty_m = r.number("com_uncertainty_m", [](double v) { return v >= 0.0 && v <= kMaxComOffsetM; },
                                     "a length in [0, " + fmt(kMaxComOffsetM) + "] m");
  robot.gravity_mps2 = r.vector3("gravity_mps2");

  forEachMap(r.child("winches"), r.key("winches"), [&](MapReader& w) {
    WinchConfig winch;
    winch.name = w.string("name");
    winch.drum_radius_m = w.positive("drum_radius_m");
    winch.drum_inertia_kgm2 = w.positive("drum_inertia_kgm2");
    winch.drum_damping_nms = w.nonNegative("drum_damping_nms");
    winch.encoder_counts_per_rev = w.integer("encoder_counts_per_rev", 1);
    if (w.has("length_offset_m")) {
      winch.length_offset_m = w.number(
          "length_offset_m", [](double v) { return std::abs(v) <= kMaxEncoderZeroOffsetM; },
          "within +-" + fmt(kMaxEncoderZeroOffsetM) + " m");
    } else {
      w.child("length_offset_m");
    }
    robot.winches.push_back(winch);
  });
  const int num_winches = static_cast<int>(robot.winches.size());

  forEachMap(r.child("cables"), r.key("cables"), [&](MapReader& c) {
    CableConfig cable;
    cable.name = c.string("name");
    const int winch_1based = c.integer("winch", 1);
    if (winch_1based > num_winches) {
      fail(c.key("winch"), "must name a winch 1.." + std::to_string(num_winches) + " of " +
                               r.key("winches") + ", got " + std::to_string(winch_1based));
    }
    cable.winch = winch_1based - 1;
    cable.p_OA = c.vector3("anchor_m");
    cable.p_MB = c.vector3("attachment_m");
    if (c.has("length_offset_m")) {
      cable.has_length_offset = true;
      cable.length_offset_m = c.number(
          "length_offset_m", [](double v) { return std::abs(v) <= kMaxCableLengthOffsetM; },
          "within +-" + fmt(kMaxCableLengthOffsetM) + " m (a drum's cables differ by millimetres)");
    } else {
      c.child("length_offset_m");
    }
    robot.cables.push_back(cable);
  });
  const int num_cables = static_cast<int>(robot.cables.size());
  if (num_cables < 6) {
    fail(r.key("cables"), "must list at least 6 cables for a wrench-closure robot, got " +
                              std::to_string(num_cables));
  }

  // Every winch winds at least one cable. Its cables need not form an exact parallelogram
  // (a surveyed geometry): validateDrumGeometry() checks that they can work.
  for (int w = 0; w < num_winches; ++w) {
    bool winds = false;
    for (const auto& cable : robot.cables) winds = winds || cable.winch == w;
    if (!winds) {
      fail(r.key("winches") + "[" + std::to_string(w) + "]",
           "('" + robot.winches[w].name + "') winds no cable of " + r.key("cables"));
    }
  }
  if (r.has("level_position_m")) {
    robot.p_level = r.vector3("level_position_m");
    robot.has_level_position = true;
  } else {
    r.child("level_position_m");
  }

  const YAML::Node fk = r.required("fk_winches");
  if (!fk.IsSequence() || fk.size() != 3) {
    fail(r.key("fk_winches"), "must be a list of 3 winch numbers, got " + describe(fk));
  }
  for (int i = 0; i < 3; ++i) {
    const std::string k = r.key("fk_winches") + "[" + std::to_string(i) + "]";
    int v = 0;
    try {
      v = fk[i].as<int>();
    } catch (const YAML::Exception&) {
      fail(k, "must be a winch number, got " + describe(fk[i]));
    }
    if (v < 1 || v > num_winches) {
      fail(k, "must be a winch 1.." + std::to_string(num_winches) + ", got " + std::to_string(v));
    }
    robot.fk_winches[i] = v - 1;
  }
  if (robot.fk_winches[0] == robot.fk_winches[1] || robot.fk_winches[0] == robot.fk_winches[2] ||
      robot.fk_winches[1] == robot.fk_winches[2]) {
    fail(r.key("fk_winches"), "must name 3 different winches");
  }

  robot.cable_axial_stiffness_n = r.positive("cable_axial_stiffness_n");
  robot.cable_damping_ratio = r.nonNegative("cable_damping_ratio");
  return robot;
}

LimitsConfig parseLimits(MapReader& r) {
  LimitsConfig limits;
  limits.t_min_n = r.nonNegative("t_min_n");
  limits.t_max_n = r.number(
      "t_max_n", [&](double v) { return v > limits.t_min_n; },
      "> limits.t_min_n (" + fmt(limits.t_min_n) + ")");
  limits.workspace_min_m = r.vector3("workspace_min_m");
  limits.workspace_max_m = r.vector3("workspace_max_m");
  for (int i = 0; i < 3; ++i) {
    if (!(limits.workspace_max_m[i] > limits.workspace_min_m[i])) {
      fail(r.key("workspace_max_m") + "[" + std::to_string(i) + "]",
           "must be > workspace_min_m[" + std::to_string(i) + "] (" +
               fmt(limits.workspace_min_m[i]) + "), got " + fmt(limits.workspace_max_m[i]));
    }
  }
  limits.max_speed_mps = r.positive("max_speed_mps");
  limits.max_accel_mps2 = r.positive("max_accel_mps2");
  limits.tension_margin_n = r.number(
      "tension_margin_n",
      [&](double v) { return v >= 0.0 && 2.0 * v < limits.t_max_n - limits.t_min_n; },
      ">= 0 and < (t_max_n - t_min_n) / 2");
  return limits;
}

ControlConfig parseControl(MapReader& r) {
  ControlConfig c;
  c.kp = r.positiveVector3("kp");
  c.kd = r.positiveVector3("kd");
  c.ki = r.positiveVector3("ki");
  // Eq. 21: s^3 + kd s^2 + kp s + ki is Hurwitz iff all > 0 and kd * kp > ki (Routh).
  for (int i = 0; i < 3; ++i) {
    if (!(c.kd[i] * c.kp[i] > c.ki[i])) {
      fail(r.key("ki") + "[" + std::to_string(i) + "]",
           "must be < kd * kp = " + fmt(c.kd[i] * c.kp[i]) +
               " for a stable closed loop (Eq. 21, Routh-Hurwitz), got " + fmt(c.ki[i]));
    }
  }
  c.integrator_limit_ms = r.positive("integrator_limit_ms");
  c.estimate_wait_ms = r.positive("estimate_wait_ms");
  c.fallback_max_s = r.positive("fallback_max_s");
  c.extrapolate_max_ms = r.positive("extrapolate_max_ms");
  c.max_setpoint_jump_m = r.positive("max_setpoint_jump_m");
  c.actuation_delay_ms = r.number(
      "actuation_delay_ms", [](double v) { return v >= 0.0 && v <= 10.0; }, "in [0, 10]");
  // Far below the control rate (a first-order filter discretised at the sample period) and far
  // above the loop's own bandwidth (6.4 Hz with the paper's gains), or off.
  c.feedback_lowpass_hz = r.number(
      "feedback_lowpass_hz", [](double v) { return v == 0.0 || (v >= 10.0 && v <= 200.0); },
      "0 (off) or in [10, 200] Hz");
  return c;
}

RatesConfig parseRates(MapReader& r) {
  RatesConfig rates;
  rates.control_rate_hz = r.positive("control_rate_hz");
  rates.physics_rate_hz = r.number(
      "physics_rate_hz",
      [&](double v) {
        const double ratio = v / rates.control_rate_hz;
        return v > 0.0 && ratio >= 1.0 && std::abs(ratio - std::round(ratio)) < 1e-9;
      },
      "a whole multiple of rates.control_rate_hz (" + fmt(rates.control_rate_hz) + ")");
  rates.heartbeat_rate_hz = r.positive("heartbeat_rate_hz");
  r.moved("estimate_stale_ms", "control.estimate_wait_ms and control.fallback_max_s");
  r.moved("command_watchdog_ms", "actuator.watchdog_ms and actuator.hold_grace_ms");
  return rates;
}

ActuatorConfig parseActuator(MapReader& r, const RatesConfig& rates) {
  ActuatorConfig a;
  const double period_ms = 1000.0 / rates.control_rate_hz;
  // At least two control periods: one late command must not trip it.
  a.watchdog_ms = r.number(
      "watchdog_ms", [&](double v) { return v >= 2.0 * period_ms && v <= 1000.0; },
      "in [2 control periods (" + fmt(2.0 * period_ms) + "), 1000] ms");
  a.hold_grace_ms = r.number(
      "hold_grace_ms", [](double v) { return v >= 0.0 && v <= 1000.0; }, "in [0, 1000] ms");
  // The stop loop runs at the control rate on measured speeds: keep it well below Nyquist.
  a.stop_bandwidth_radps = r.number(
      "stop_bandwidth_radps", [&](double v) { return v > 0.0 && v <= 0.1 * 2.0 * 3.14159265358979 * rates.control_rate_hz; },
      "> 0 and <= a tenth of the control rate in rad/s (" + fmt(0.2 * 3.14159265358979 * rates.control_rate_hz) + ")");
  a.stop_jerk_mps3 = r.number(
      "stop_jerk_mps3", [](double v) { return v > 0.0 && v <= 1.0e6; }, "> 0 and <= 1e6 m/s^3");
  return a;
}

// Longest fault time and largest jump accepted: beyond them it is a typo, not an experiment.
constexpr double kMaxFaultTimeS = 1e6;
constexpr double kMaxEncoderJumpM = 1.0;

// sim.encoder_fault (and a scenario's encoder_fault): see EncoderFault.
EncoderFault readEncoderFault(MapReader& r, std::size_t num_winches) {
  EncoderFault f;
  const int n = static_cast<int>(num_winches);
  f.winch = r.integer("winch", 1) - 1;
  if (f.winch >= n) {
    fail(r.key("winch"), "must be a winch of the robot, 1.." + std::to_string(n) + ", got " + std::to_string(f.winch + 1));
  }
  const std::string kind = r.string("kind");
  if (kind == "stuck") {
    f.kind = EncoderFault::Kind::kStuck;
  } else if (kind == "jump") {
    f.kind = EncoderFault::Kind::kJump;
  } else {
    fail(r.key("kind"), "must be 'stuck' or 'jump', got '" + kind + "'");
  }
  f.at_s = r.number(
      "at_s", [](double v) { return v >= 0.0 && v <= kMaxFaultTimeS; }, "in [0, " + fmt(kMaxFaultTimeS) + "] s of sim time");
  f.duration_s = r.number(
      "duration_s", [](double v) { return v >= 0.0 && v <= kMaxFaultTimeS; },
      "in [0, " + fmt(kMaxFaultTimeS) + "] s (0: until the end of the run)");
  if (f.kind == EncoderFault::Kind::kJump) {
    f.offset_m = r.number(
        "offset_m", [](double v) { return v != 0.0 && std::abs(v) <= kMaxEncoderJumpM; },
        "non-zero and within +-" + fmt(kMaxEncoderJumpM) + " m");
  } else if (r.has("offset_m")) {
    r.child("offset_m");
    fail(r.key("offset_m"), "is for kind 'jump' only (a stuck encoder keeps its last reading)");
  }
  return f;
}

SimConfig parseSim(MapReader& r, const RobotConfig& robot) {
  SimConfig sim;
  const std::string model = r.string("cable_model");
  if (model == "ideal") {
    sim.cable_model = CableModel::kIdeal;
  } else if (model == "elastic") {
    sim.cable_model = CableModel::kElastic;
  } else {
    fail(r.key("cable_model"), "must be 'ideal' or 'elastic', got '" + model + "'");
  }
  sim.quantize_encoders = r.boolean("quantize_encoders");
  sim.encoder_noise_counts = r.nonNegative("encoder_noise_counts");
  sim.speed_noise_mps = r.nonNegative("speed_noise_mps");
  sim.tension_noise_n = r.nonNegative("tension_noise_n");
  sim.seed = r.integer("seed", 0);
  sim.lockstep_timeout_ms = r.positive("lockstep_timeout_ms");
  constexpr double kMaxExtraDelayMs = 100.0;   // far beyond any drive's latency; keeps the delay line small
  sim.extra_delay_ms = r.number(
      "extra_delay_ms", [](double v) { return v >= 0.0 && v <= kMaxExtraDelayMs; }, "in [0, 100]");
  const std::size_t n = robot.winches.size();
  if (r.has("encoder_zero_offset_m")) {
    sim.encoder_zero_offset_m = r.numberList(
        "encoder_zero_offset_m", n, [](double v) { return std::abs(v) <= kMaxEncoderZeroOffsetM; },
        "within +-" + fmt(kMaxEncoderZeroOffsetM) + " m (one per robot.winches entry)");
  } else {
    r.child("encoder_zero_offset_m");
    sim.encoder_zero_offset_m.assign(n, 0.0);
  }
  if (r.has("encoder_fault")) {
    MapReader f(r.child("encoder_fault"), r.key("encoder_fault"));
    sim.encoder_fault = readEncoderFault(f, n);
    f.rejectUnknownKeys();
  } else {
    r.child("encoder_fault");
  }
  return sim;
}

EstimatorConfig parseEstimator(MapReader& r) {
  EstimatorConfig e;
  e.encoder_sigma_counts = r.positive("encoder_sigma_counts");
  e.robust_loss_scale = r.positive("robust_loss_scale");
  e.max_iterations = r.integer("max_iterations", 1);
  e.fault_threshold_sigma = r.positive("fault_threshold_sigma");
  // The process noise of the filter that had no input: its meaning is gone with it, so it is
  // refused by name rather than ignored.
  r.removed("accel_noise_mps2",
            "the velocity filter is driven by the measured tensions: set estimator.tension_sigma_n and "
            "estimator.disturbance_walk_mps2_per_sqrt_s instead (docs/model.md §10)");
  e.tension_sigma_n = r.number(
      "tension_sigma_n", [](double v) { return v >= 0.0 && v <= 100.0; }, "in [0, 100] N");
  e.disturbance_walk_mps2_per_sqrt_s = r.number(
      "disturbance_walk_mps2_per_sqrt_s", [](double v) { return v > 0.0 && v <= 1e4; }, "in (0, 1e4]");
  e.tension_blend_tau_s = r.number(
      "tension_blend_tau_s", [](double v) { return v >= 0.0 && v <= 10.0; },
      "in [0, 10] s (0: the measured tensions alone drive the velocity filter)");
  e.compensate_stretch = r.boolean("compensate_stretch");
  e.compensate_tilt = r.boolean("compensate_tilt");
  e.model_sigma_m = r.nonNegative("model_sigma_m");
  e.elastic_model_sigma_m = r.nonNegative("elastic_model_sigma_m");
  e.identify_compliance = r.boolean("identify_compliance");
  e.compliance_scale_min = r.number(
      "compliance_scale_min", [](double v) { return v > 0.0 && v <= 1.0; }, "in (0, 1] (c = 1 is the model's EA)");
  e.compliance_scale_max = r.number(
      "compliance_scale_max", [](double v) { return v >= 1.0 && v <= kMaxComplianceScale; },
      "in [1, " + fmt(kMaxComplianceScale) + "] (c = 1 is the model's EA)");
  e.compliance_prior_sigma = r.positive("compliance_prior_sigma");
  e.compliance_walk_per_sqrt_s = r.nonNegative("compliance_walk_per_sqrt_s");
  e.compliance_noise_m = r.positive("compliance_noise_m");
  e.identify_com_offset = r.boolean("identify_com_offset");
  return e;
}

PlannerConfig parsePlanner(MapReader& r) {
  PlannerConfig p;
  p.check_step_s = r.positive("check_step_s");
  p.segment_s = r.positive("segment_s");
  p.max_duration_s = r.positive("max_duration_s");
  p.max_waypoints = r.integer("max_waypoints", 2);
  return p;
}

DrivesConfig parseDrives(MapReader& r, const RobotConfig& robot) {
  DrivesConfig d;
  d.present = true;
  const std::size_t n = robot.winches.size();
  const auto whole = [](double v) { return v == std::floor(v); };
  const std::vector<double> ids = r.numberList(
      "node_ids", n, [&](double v) { return whole(v) && v >= 1 && v <= 127; },
      "a CANopen node id, a whole number 1..127 (one per robot.winches entry)");
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (ids[i] == ids[j]) {
        fail(r.key("node_ids") + "[" + std::to_string(i) + "]",
             "must differ from every other node id, got " + fmt(ids[i]) + " twice");
      }
    }
    d.node_ids.push_back(static_cast<int>(ids[i]));
  }
  d.gear_ratio = r.positive("gear_ratio");
  d.rated_torque_nm = r.positive("rated_torque_nm");
  d.zero_offset_counts = r.numberList(
      "zero_offset_counts", n, [&](double v) { return whole(v) && std::abs(v) < 2.0e9; },
      "a whole number of counts within the INT32 range");
  d.sdo_timeout_ms = r.positive("sdo_timeout_ms");
  d.boot_timeout_ms = r.positive("boot_timeout_ms");
  d.heartbeat_producer_ms = r.number(
      "heartbeat_producer_ms", [&](double v) { return whole(v) && v >= 1 && v <= 65535; },
      "a whole number of ms 1..65535 (object 0x1017, UNSIGNED16)");
  d.heartbeat_timeout_ms = r.number(
      "heartbeat_timeout_ms", [&](double v) { return v > d.heartbeat_producer_ms; },
      "> drives.heartbeat_producer_ms (" + fmt(d.heartbeat_producer_ms) + ")");
  d.tpdo_timeout_cycles = r.integer("tpdo_timeout_cycles", 1);
  r.moved("command_timeout_ms", "actuator.watchdog_ms");
  r.moved("hold_grace_ms", "actuator.hold_grace_ms");
  d.sync_timeout_ms = r.positive("sync_timeout_ms");
  d.rpdo_transmission_type = r.integer("rpdo_transmission_type", 0);
  if (d.rpdo_transmission_type != 1 && d.rpdo_transmission_type != 255) {
    fail(r.key("rpdo_transmission_type"),
         "must be 1 (synchronous: actuated at the next SYNC) or 255 (event-driven: actuated on reception), got " +
             std::to_string(d.rpdo_transmission_type));
  }
  return d;
}

bool isIpv4(const std::string& text) {
  in_addr addr{};
  return inet_pton(AF_INET, text.c_str(), &addr) == 1;
}

// The optional dds: section (the DDS bridge). `config_dir` resolves relative security paths.
DdsConfig parseDds(MapReader& r, const std::string& config_dir) {
  DdsConfig d;
  d.domain_id = r.integer("domain_id", 0);
  if (d.domain_id > 232) {
    // With the RTPS default port mapping (PB 7400, DG 250) the highest usable domain is 232.
    fail(r.key("domain_id"), "must be <= 232 (RTPS port mapping), got " + std::to_string(d.domain_id));
  }
  if (r.has("interface")) {
    fail(r.key("interface"), "is now dds.interfaces, a list of IPv4 addresses, e.g. [127.0.0.1, 192.168.10.2] "
                             "(loopback for the supervisors of this host, plus the LAN address)");
  }
  auto addressList = [&](const std::string& name) {
    const YAML::Node list = r.required(name);
    if (!list.IsSequence() || list.size() == 0) {
      fail(r.key(name), "must be a non-empty list of IPv4 addresses, got " + describe(list));
    }
    std::vector<std::string> out;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string k = r.key(name) + "[" + std::to_string(i) + "]";
      if (!list[i].IsScalar() || !isIpv4(list[i].Scalar())) {
        fail(k, "must be an IPv4 address such as 127.0.0.1, got " + describe(list[i]));
      }
      for (const auto& earlier : out) {
        if (earlier == list[i].Scalar()) fail(k, "repeats " + earlier);
      }
      out.push_back(list[i].Scalar());
    }
    return out;
  };
  d.interfaces = addressList("interfaces");
  d.initial_peers = addressList("initial_peers");
  d.shared_memory = r.boolean("shared_memory");
  d.state_rate_hz = r.number("state_rate_hz", [](double v) { return v > 0.0 && v <= 1000.0; }, "in (0, 1000]");
  d.health_rate_hz = r.number("health_rate_hz", [](double v) { return v > 0.0 && v <= 1000.0; }, "in (0, 1000]");
  const double slowest_period_ms = 1000.0 / std::min(d.state_rate_hz, d.health_rate_hz);
  d.deadline_ms = r.number(
      "deadline_ms", [&](double v) { return v > slowest_period_ms; },
      "> the slower publication period (" + fmt(slowest_period_ms) + " ms)");
  d.stale_ms = r.positive("stale_ms");
  d.heartbeat_timeout_ms = r.positive("heartbeat_timeout_ms");
  d.ack_timeout_ms = r.positive("ack_timeout_ms");
  d.max_commands_per_s = r.positive("max_commands_per_s");
  d.command_burst = r.integer("command_burst", 1);
  const YAML::Node sec = r.child("security");
  if (sec.IsDefined() && !sec.IsNull()) {
    MapReader s(sec, r.key("security"));
    auto path = [&](const std::string& name) {
      std::string p = s.string(name);
      if (p[0] != '/' && !config_dir.empty()) p = config_dir + "/" + p;
      std::ifstream probe(p);
      if (!probe) fail(s.key(name), "names a file that cannot be read: '" + p + "'");
      return p;
    };
    d.security.identity_ca = path("identity_ca");
    d.security.identity_certificate = path("identity_certificate");
    d.security.private_key = path("private_key");
    d.security.permissions_ca = path("permissions_ca");
    d.security.governance = path("governance");
    d.security.permissions = path("permissions");
    s.rejectUnknownKeys();
  }
  return d;
}

}  // namespace

const char* toString(CableModel model) {
  return model == CableModel::kElastic ? "elastic" : "ideal";
}

const char* toString(EncoderFault::Kind kind) { return kind == EncoderFault::Kind::kJump ? "jump" : "stuck"; }

std::string encoderFaultYaml(const EncoderFault& f) {
  const auto exact = [](double v) {   // round-trips: the fault read back is the same
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  };
  std::string y = "{winch: " + std::to_string(f.winch + 1) + ", kind: " + toString(f.kind) + ", at_s: " + exact(f.at_s) +
                  ", duration_s: " + exact(f.duration_s);
  if (f.kind == EncoderFault::Kind::kJump) y += ", offset_m: " + exact(f.offset_m);
  return y + "}";
}

EncoderFault parseEncoderFault(const std::string& yaml_text, const std::string& key, std::size_t num_winches) {
  YAML::Node node;
  try {
    node = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(key + " is not valid YAML: " + e.what());
  }
  MapReader r(node, key);
  EncoderFault f = readEncoderFault(r, num_winches);
  r.rejectUnknownKeys();
  return f;
}

std::string simConfigWithEncoderFault(const std::string& yaml_text, const EncoderFault& fault, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap() || !root["sim"].IsMap()) throw ConfigError(source + ": has no sim: section");
  root["sim"]["encoder_fault"] = YAML::Load(encoderFaultYaml(fault));
  root.remove("dds");
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  std::string text = std::string(out.c_str()) + "\n";
  parseConfig(text, source + " (with sim.encoder_fault)");
  return text;
}

void applyCableModel(LcdrConfig& config, CableModel model) {
  if (model == CableModel::kIdeal) {
    config.estimator.compensate_stretch = false;
  } else {
    config.estimator.compensate_stretch = true;
    config.estimator.model_sigma_m = config.estimator.elastic_model_sigma_m;
  }
}

namespace {

// The drums' cables as they can work (docs/model.md §15). A drum winds one length, so its
// cables' lengths differ by the constant delta_k and the platform turns by the small
// rotation those differences impose. Refused: a pair whose cables cross, whose anchors or
// attachment points (nearly) coincide, that is too far from a parallelogram, whose three
// pair constraints do not fix the rotation, or that turns the platform by more than
// kMaxPlatformRotationRad in the workspace box (the first Newton step of RobotModel's
// rotation solve, from R = I, at the box's corners and centre and at the level position).
void validateDrumGeometry(RobotConfig& robot, const LimitsConfig& limits) {
  if (!robot.has_level_position) {
    robot.p_level = 0.5 * (limits.workspace_min_m + limits.workspace_max_m);
  } else if (!((robot.p_level.array() >= limits.workspace_min_m.array()).all() &&
               (robot.p_level.array() <= limits.workspace_max_m.array()).all())) {
    fail("robot.level_position_m", "must lie in the workspace box limits.workspace_min_m .. workspace_max_m, got [" +
                                       fmt(robot.p_level.x()) + ", " + fmt(robot.p_level.y()) + ", " +
                                       fmt(robot.p_level.z()) + "]");
  }
  const int m = static_cast<int>(robot.cables.size());
  const auto cableKey = [](int k) { return "robot.cables[" + std::to_string(k) + "]"; };
  std::vector<double> delta(static_cast<std::size_t>(m), 0.0);
  std::vector<std::array<int, 2>> pairs;
  bool parallelogram = true;
  for (int w = 0; w < static_cast<int>(robot.winches.size()); ++w) {
    int k0 = -1;
    for (int k = 0; k < m; ++k) {
      const CableConfig& c = robot.cables[static_cast<std::size_t>(k)];
      if (c.winch != w) continue;
      if (k0 < 0) {
        k0 = k;
        if (c.has_length_offset) {
          fail(cableKey(k) + ".length_offset_m",
               "must not be given for '" + c.name + "', the first cable of winch " + std::to_string(w + 1) +
                   ": its length is the winch's length (offset 0); give the offsets of the winch's other cables");
        }
        continue;
      }
      const CableConfig& c0 = robot.cables[static_cast<std::size_t>(k0)];
      const std::string which = "'" + c.name + "' and '" + c0.name + "' (winch " + std::to_string(w + 1) + ")";
      const Eigen::Vector3d da = c.p_OA - c0.p_OA;
      const Eigen::Vector3d db = c.p_MB - c0.p_MB;
      if (da.norm() < kMinPairSpacingM || db.norm() < kMinPairSpacingM) {
        fail(cableKey(k), which + " form a degenerate pair: anchors " + fmt(da.norm()) + " m and attachment points " +
                              fmt(db.norm()) + " m apart, both must be >= " + fmt(kMinPairSpacingM) + " m");
      }
      if (!(da.dot(db) > 0.0)) {
        fail(cableKey(k), which + " cross: their anchors lie in the opposite order to their attachment points");
      }
      const double off = (da - db).norm();
      if (off > kMaxParallelogramErrorM) {
        fail(cableKey(k), which + " are " + fmt(off) + " m off a parallelogram ((a - b) of the two cables differ by that), must be <= " +
                              fmt(kMaxParallelogramErrorM) + " m");
      }
      if (c.has_length_offset) {
        delta[static_cast<std::size_t>(k)] = c.length_offset_m;
      } else if (off > 1e-9) {   // RobotModel's exact-parallelogram tolerance
        delta[static_cast<std::size_t>(k)] =
            (robot.p_level + c.p_MB - c.p_OA).norm() - (robot.p_level + c0.p_MB - c0.p_OA).norm();
      }
      if (off > 1e-9 || delta[static_cast<std::size_t>(k)] != 0.0) parallelogram = false;
      pairs.push_back({k0, k});
    }
  }
  if (parallelogram) return;   // R_OM = I everywhere: nothing more to check
  if (pairs.size() != 3) {
    fail("robot.cables", "drums whose cables are not an exact parallelogram need exactly 3 pairs (cables beyond "
                         "the first of their winch) to fix the platform's rotation, got " + std::to_string(pairs.size()));
  }
  std::vector<Eigen::Vector3d> points = {robot.p_level, 0.5 * (limits.workspace_min_m + limits.workspace_max_m)};
  for (int i = 0; i < 8; ++i) {
    Eigen::Vector3d p;
    for (int j = 0; j < 3; ++j) p[j] = ((i >> j) & 1) ? limits.workspace_max_m[j] : limits.workspace_min_m[j];
    points.push_back(p);
  }
  for (const Eigen::Vector3d& p : points) {
    Eigen::Matrix3d A;
    Eigen::Vector3d r;
    for (int i = 0; i < 3; ++i) {
      const CableConfig& c0 = robot.cables[static_cast<std::size_t>(pairs[static_cast<std::size_t>(i)][0])];
      const CableConfig& c = robot.cables[static_cast<std::size_t>(pairs[static_cast<std::size_t>(i)][1])];
      const Eigen::Vector3d l0 = p + c0.p_MB - c0.p_OA;
      const Eigen::Vector3d l = p + c.p_MB - c.p_OA;
      r[i] = l.norm() - l0.norm() - delta[static_cast<std::size_t>(pairs[static_cast<std::size_t>(i)][1])];
      A.row(i) = (c.p_MB.cross(l.normalized()) - c0.p_MB.cross(l0.normalized())).transpose();
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(A);
    const Eigen::Vector3d sv = svd.singularValues();
    const std::string at = "at p_OM = [" + fmt(p.x()) + ", " + fmt(p.y()) + ", " + fmt(p.z()) + "] m";
    if (!(sv[2] > kMinPairConditioning * sv[0])) {
      fail("robot.cables", "the three pairs do not fix the platform's rotation " + at +
                               " (a pair's two cables nearly in one line with its spacing, or the pairs parallel): "
                               "singular-value ratio " + fmt(sv[2] / sv[0]) + ", must be > " + fmt(kMinPairConditioning));
    }
    const double angle = (A.inverse() * r).norm();
    if (!(angle <= kMaxPlatformRotationRad)) {
      fail("robot.cables", "the pairs' offsets from a parallelogram turn the platform by " + fmt(angle) + " rad " + at +
                               " (the workspace box's corners and centre are checked), must be <= " +
                               fmt(kMaxPlatformRotationRad) + " rad");
    }
  }
}

// One required section: parsed by `parse`, then every key it did not read is refused.
template <class Parse>
auto section(MapReader& top, const char* name, Parse parse) {
  MapReader r(top.child(name), name);
  auto out = parse(r);
  r.rejectUnknownKeys();
  return out;
}

}  // namespace

LcdrConfig parseConfig(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": not valid YAML: " + e.what());
  }
  try {
    LcdrConfig config;
    config.source = source;
    MapReader top(root, "");
    config.robot = section(top, "robot", parseRobot);
    config.limits = section(top, "limits", parseLimits);
    validateDrumGeometry(config.robot, config.limits);
    config.control = section(top, "control", parseControl);
    config.rates = section(top, "rates", parseRates);
    config.actuator = section(top, "actuator", [&](MapReader& r) { return parseActuator(r, config.rates); });
    config.sim = section(top, "sim", [&](MapReader& r) { return parseSim(r, config.robot); });
    config.estimator = section(top, "estimator", parseEstimator);
    config.planner = section(top, "planner", parsePlanner);
    if (top.has("drives")) {   // optional: only the drive gateway and the emulated drives need it
      MapReader r(top.child("drives"), "drives");
      config.drives = parseDrives(r, config.robot);
      r.rejectUnknownKeys();
    } else {
      top.child("drives");
    }
    {
      // Optional: without it the bridge uses DdsConfig's defaults.
      const YAML::Node dds = top.child("dds");
      if (dds.IsDefined() && !dds.IsNull()) {
        const auto slash = source.rfind('/');
        const std::string dir = source.front() == '<' ? "" : slash == std::string::npos ? "." : source.substr(0, slash);
        MapReader r(dds, "dds");
        config.dds = parseDds(r, dir);
        r.rejectUnknownKeys();
      }
    }
    top.rejectUnknownKeys();
    return config;
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

DdsConfig loadDdsConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(buffer.str());
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw ConfigError(path + ": must be a map with a dds: section");
  if (root.size() != 1 || !root["dds"]) return parseConfig(buffer.str(), path).dds;   // a whole lcdr.yaml
  try {
    const auto slash = path.rfind('/');
    MapReader r(root["dds"], "dds");
    DdsConfig d = parseDds(r, slash == std::string::npos ? "." : path.substr(0, slash));
    r.rejectUnknownKeys();
    return d;
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

LcdrConfig loadConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parseConfig(buffer.str(), path);
}

}  // namespace lcdr::config
