#include "lcdr/scenario/scenario.h"

#include <cmath>
#include <filesystem>
#include <set>

#include <yaml-cpp/yaml.h>

#include "lcdr/trajectory/quintic.h"

namespace lcdr::scenario {
namespace {

using config::ConfigError;

[[noreturn]] void fail(const std::string& key, const std::string& what) { throw ConfigError(key + " " + what); }

void checkKeys(const YAML::Node& map, const std::string& where, const std::set<std::string>& known) {
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (known.count(k) == 0) fail(where.empty() ? k : where + "." + k, "is not a known key");
  }
}

double number(const YAML::Node& n, const std::string& key) {
  if (!n.IsDefined() || n.IsNull()) fail(key, "is missing");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(key, "must be a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("a list or map")) + "'");
  }
  if (!std::isfinite(v)) fail(key, "must be finite, got " + n.Scalar());
  return v;
}

double optionalNumber(const YAML::Node& map, const std::string& name, const std::string& where, double def) {
  const YAML::Node n = map[name];
  return (n.IsDefined() && !n.IsNull()) ? number(n, where + name) : def;
}

Eigen::Vector3d vector3(const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) fail(key, "must be a list of 3 numbers [x, y, z]");
  return {number(n[0], key + "[0]"), number(n[1], key + "[1]"), number(n[2], key + "[2]")};
}

}  // namespace

double circleTimeAtBeta(double beta_rad, double duration_s) {
  const double target = beta_rad / (2.0 * M_PI);   // s(tau) = target
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (trajectory::quinticScaling(mid).s < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) * duration_s;
}

Scenario loadScenario(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open scenario file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": not valid YAML: " + e.what());
  }
  try {
    if (!root.IsMap()) fail("the top level", "must be a map");
    checkKeys(root, "", {"name", "description", "cable_model", "start_pos_m", "settle_s", "after_s", "mission",
                         "disturbance", "process_faults", "encoder_fault", "config"});
    Scenario s;
    s.source = path;
    if (!root["name"].IsScalar()) fail("name", "is missing");
    s.name = root["name"].as<std::string>();
    if (root["description"].IsScalar()) s.description = root["description"].as<std::string>();
    if (root["cable_model"].IsDefined()) {
      const std::string m = root["cable_model"].as<std::string>();
      if (m == "ideal") {
        s.cable_model = config::CableModel::kIdeal;
      } else if (m == "elastic") {
        s.cable_model = config::CableModel::kElastic;
      } else {
        fail("cable_model", "must be 'ideal' or 'elastic', got '" + m + "'");
      }
    }
    if (root["start_pos_m"].IsDefined()) s.start_pos_m = vector3(root["start_pos_m"], "start_pos_m");
    s.settle_s = optionalNumber(root, "settle_s", "", s.settle_s);
    s.after_s = optionalNumber(root, "after_s", "", s.after_s);
    if (s.settle_s < 0.05) fail("settle_s", "must be >= 0.05 (the chain needs a moment to start)");
    if (s.after_s < 0.0) fail("after_s", "must be >= 0");

    const YAML::Node m = root["mission"];
    if (!m.IsMap()) fail("mission", "is missing (expected a map)");
    checkKeys(m, "mission", {"kind", "center_m", "radius_m", "duration_s", "target_m", "waypoints_m", "max_speed_mps"});
    const std::string kind = m["kind"].IsScalar() ? m["kind"].as<std::string>() : "";
    Mission& mission = s.mission;
    if (kind == "circle") {
      mission.kind = Mission::Kind::kCircle;
      if (m["center_m"].IsDefined()) mission.center_m = vector3(m["center_m"], "mission.center_m");
      mission.radius_m = optionalNumber(m, "radius_m", "mission.", mission.radius_m);
      mission.duration_s = optionalNumber(m, "duration_s", "mission.", mission.duration_s);
      if (!(mission.radius_m > 0.0)) fail("mission.radius_m", "must be > 0");
      if (!(mission.duration_s > 0.0)) fail("mission.duration_s", "must be > 0");
    } else if (kind == "move_to") {
      mission.kind = Mission::Kind::kMoveTo;
      mission.target_m = vector3(m["target_m"], "mission.target_m");
    } else if (kind == "waypoints") {
      mission.kind = Mission::Kind::kWaypoints;
      const YAML::Node w = m["waypoints_m"];
      if (!w.IsSequence() || w.size() < 1) fail("mission.waypoints_m", "must be a list of [x, y, z]");
      for (std::size_t i = 0; i < w.size(); ++i) {
        mission.waypoints_m.push_back(vector3(w[i], "mission.waypoints_m[" + std::to_string(i) + "]"));
      }
    } else {
      fail("mission.kind", "must be circle, move_to or waypoints, got '" + kind + "'");
    }
    mission.max_speed_mps = optionalNumber(m, "max_speed_mps", "mission.", 0.0);
    if (mission.max_speed_mps < 0.0) fail("mission.max_speed_mps", "must be >= 0");

    const YAML::Node d = root["disturbance"];
    if (d.IsDefined() && !d.IsNull()) {
      if (!d.IsMap()) fail("disturbance", "must be a map");
      checkKeys(d, "disturbance", {"at_beta_rad", "at_s", "force_n", "duration_s"});
      Disturbance dist;
      if (d["at_beta_rad"].IsDefined()) dist.at_beta_rad = number(d["at_beta_rad"], "disturbance.at_beta_rad");
      if (d["at_s"].IsDefined()) dist.at_s = number(d["at_s"], "disturbance.at_s");
      if (dist.at_beta_rad.has_value() == dist.at_s.has_value()) {
        fail("disturbance", "needs exactly one of at_beta_rad and at_s");
      }
      if (dist.at_beta_rad && (mission.kind != Mission::Kind::kCircle || *dist.at_beta_rad < 0.0 ||
                               *dist.at_beta_rad > 2.0 * M_PI)) {
        fail("disturbance.at_beta_rad", "needs a circle mission and a value in [0, 2 pi]");
      }
      if (dist.at_s && *dist.at_s < 0.0) fail("disturbance.at_s", "must be >= 0");
      dist.force_n = vector3(d["force_n"], "disturbance.force_n");
      dist.duration_s = optionalNumber(d, "duration_s", "disturbance.", 0.0);
      if (dist.duration_s < 0.0) fail("disturbance.duration_s", "must be >= 0");
      s.disturbance = dist;
    }
    if (const YAML::Node faults = root["process_faults"]; faults.IsDefined()) {
      if (!faults.IsSequence()) fail("process_faults", "must be a list");
      for (std::size_t i = 0; i < faults.size(); ++i) {
        const std::string key = "process_faults[" + std::to_string(i) + "]";
        const YAML::Node f = faults[i];
        if (!f.IsMap()) fail(key, "must be a map");
        checkKeys(f, key, {"process", "action", "at_s", "duration_s"});
        ProcessFault pf;
        if (!f["process"].IsScalar() || f["process"].as<std::string>().empty()) fail(key + ".process", "is missing");
        pf.process = f["process"].as<std::string>();
        const std::string action = f["action"].IsScalar() ? f["action"].as<std::string>() : "";
        if (action == "stop") {
          pf.action = ProcessFault::Action::kStop;
        } else if (action == "kill") {
          pf.action = ProcessFault::Action::kKill;
        } else {
          fail(key + ".action", "must be stop or kill, got '" + action + "'");
        }
        pf.at_s = number(f["at_s"], key + ".at_s");
        if (pf.at_s < 0.0) fail(key + ".at_s", "must be >= 0");
        pf.duration_s = optionalNumber(f, "duration_s", key + ".", 0.0);
        if (pf.action == ProcessFault::Action::kStop && !(pf.duration_s > 0.0 && pf.duration_s <= 60.0)) {
          fail(key + ".duration_s", "must be in (0, 60] for stop");
        }
        s.process_faults.push_back(pf);
      }
    }
    if (root["config"].IsDefined()) {
      std::filesystem::path p = root["config"].as<std::string>();
      if (p.is_relative()) p = std::filesystem::path(path).parent_path() / p;
      s.config_path = std::filesystem::absolute(p).string();
    }
    if (const YAML::Node f = root["encoder_fault"]; f.IsDefined()) {
      // The rule of sim.encoder_fault, for the robot of the scenario's config.
      const config::LcdrConfig robot = config::loadConfig(s.config_path.empty() ? LCDR_DEFAULT_CONFIG : s.config_path);
      s.encoder_fault = config::parseEncoderFault(YAML::Dump(f), "encoder_fault", robot.robot.winches.size());
    }
    return s;
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

mission_request_t missionMessage(const Mission& m, std::int64_t request_id) {
  mission_request_t r{};
  r.request_id = request_id;
  r.max_speed_mps = m.max_speed_mps;
  switch (m.kind) {
    case Mission::Kind::kCircle:
      r.kind = mission_request_t::KIND_CIRCLE;
      for (int i = 0; i < 3; ++i) r.center_m[i] = m.center_m[i];
      r.radius_m = m.radius_m;
      r.duration_s = m.duration_s;
      break;
    case Mission::Kind::kMoveTo:
      r.kind = mission_request_t::KIND_MOVE_TO;
      for (int i = 0; i < 3; ++i) r.target_m[i] = m.target_m[i];
      break;
    case Mission::Kind::kWaypoints:
      r.kind = mission_request_t::KIND_WAYPOINTS;
      r.num_waypoints = static_cast<std::int16_t>(m.waypoints_m.size());
      for (const auto& w : m.waypoints_m) r.waypoints_m.push_back({w.x(), w.y(), w.z()});
      break;
  }
  return r;
}

}  // namespace lcdr::scenario
