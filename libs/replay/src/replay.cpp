#include "lcdr/replay/replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/control/controller_node.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/estimation/estimator_node.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/runlog/log_reader.h"

namespace lcdr::replay {
namespace {

using runlog::LogError;

// Clears what cannot repeat between two runs of the same computation.
void normalise(pose_estimate_t& m) {
  m.seq = 0;
  m.solve_time_us = 0.0;
}
void normalise(cable_cmd_t& m) { m.seq = 0; }
void normalise(controller_status_t& m) {
  m.seq = 0;
  m.solve_time_us = 0.0;
}

double difference(const pose_estimate_t& a, const pose_estimate_t& b) {
  double d = 0.0;
  for (int i = 0; i < 3; ++i) d = std::max(d, std::abs(a.position_m[i] - b.position_m[i]));
  return d;
}
double difference(const cable_cmd_t& a, const cable_cmd_t& b) {
  if (a.num_cables != b.num_cables) return INFINITY;
  double d = 0.0;
  for (int i = 0; i < a.num_cables; ++i) d = std::max(d, std::abs(a.cable_tension_n[i] - b.cable_tension_n[i]));
  return d;
}
double difference(const controller_status_t& a, const controller_status_t& b) {
  double d = 0.0;
  for (int i = 0; i < 3; ++i) d = std::max(d, std::abs(a.tracking_error_m[i] - b.tracking_error_m[i]));
  return d;
}

template <class Msg>
std::vector<std::uint8_t> encoded(Msg m) {
  normalise(m);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

// One output channel: the recorded messages by sensor_utime, then the replayed ones
// compared as they come.
class Channel {
 public:
  virtual ~Channel() = default;
  virtual void record(const lcm::LogEvent& e) = 0;
  virtual void replayed(const void* data, int size) = 0;
  virtual OutputComparison finish() = 0;
};

template <class Msg>
class TypedChannel : public Channel {
 public:
  TypedChannel(std::string channel, std::string quantity) {
    c_.channel = std::move(channel);
    c_.quantity = std::move(quantity);
  }
  void record(const lcm::LogEvent& e) override {
    Msg m;
    if (!runlog::decodeEvent(e, m)) return;
    recorded_.emplace(m.sensor_utime, m);   // the first answer per sample
  }
  void replayed(const void* data, int size) override {
    Msg m;
    if (m.decode(data, 0, size) < 0) return;
    if (!seen_.insert(m.sensor_utime).second) return;
    ++c_.replayed;
    const auto it = recorded_.find(m.sensor_utime);
    if (it == recorded_.end()) {
      // After the last recorded answer: the live run was stopped before answering.
      if (recorded_.empty() || m.sensor_utime > recorded_.rbegin()->first) {
        ++c_.after_recording;
      } else {
        ++c_.not_in_recording;
      }
      return;
    }
    ++c_.compared;
    if (encoded(it->second) == encoded(m)) {
      ++c_.identical;
    } else {
      ++c_.different;
      c_.max_abs_diff = std::max(c_.max_abs_diff, difference(it->second, m));
      if (c_.first_difference_utime < 0) c_.first_difference_utime = m.sensor_utime;
    }
  }
  OutputComparison finish() override {
    c_.recorded = static_cast<std::int64_t>(recorded_.size());
    for (const auto& kv : recorded_)
      if (!seen_.count(kv.first)) ++c_.missing_in_replay;
    return c_;
  }

 private:
  OutputComparison c_;
  std::map<std::int64_t, Msg> recorded_;
  std::set<std::int64_t> seen_;
};

struct Capture {
  Channel* channel = nullptr;
  lcm::LogFile* out = nullptr;
  const lcm::LogEvent* cause = nullptr;   // the input being handled: its time stamp is the output's
  std::string name;
  std::map<std::int64_t, std::vector<std::uint8_t>>* pending = nullptr;   // estimates for the controller
  void handle(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    channel->replayed(rbuf->data, static_cast<int>(rbuf->data_size));
    if (pending != nullptr) {
      pose_estimate_t m;
      if (m.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) >= 0) {
        const auto* bytes = static_cast<const std::uint8_t*>(rbuf->data);
        (*pending)[m.sensor_utime].assign(bytes, bytes + rbuf->data_size);
      }
    }
    if (out != nullptr && cause != nullptr) {
      lcm::LogEvent e{};
      e.timestamp = cause->timestamp;
      e.channel = name;
      e.datalen = static_cast<std::int32_t>(rbuf->data_size);
      e.data = rbuf->data;
      out->writeEvent(&e);
    }
  }
};

}  // namespace

std::optional<Stages> parseStages(const std::string& text) {
  if (text == "estimator") return Stages::kEstimator;
  if (text == "controller") return Stages::kController;
  if (text == "estimator+controller" || text == "controller+estimator") return Stages::kEstimatorController;
  return std::nullopt;
}

std::string toString(Stages stages) {
  switch (stages) {
    case Stages::kEstimator:
      return "estimator";
    case Stages::kController:
      return "controller";
    case Stages::kEstimatorController:
      return "estimator+controller";
  }
  return "?";
}

bool ReplayResult::identical() const {
  for (const auto& o : outputs)
    if (o.different > 0 || o.missing_in_replay > 0 || o.not_in_recording > 0 || o.compared == 0) return false;
  return !outputs.empty();
}

ReplayResult replayLog(const ReplayOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  ReplayResult result;
  const bool estimator = options.stages != Stages::kController;
  const bool controller = options.stages != Stages::kEstimator;

  // The replayed stages' outputs, and the inputs fed to them.
  std::map<std::string, std::unique_ptr<Channel>> outputs;
  if (estimator)
    outputs[channels::POSE_ESTIMATE] =
        std::make_unique<TypedChannel<pose_estimate_t>>(channels::POSE_ESTIMATE, "position [m]");
  if (controller) {
    outputs[channels::CABLE_CMD] = std::make_unique<TypedChannel<cable_cmd_t>>(channels::CABLE_CMD, "tension [N]");
    outputs[channels::CONTROLLER_STATUS] =
        std::make_unique<TypedChannel<controller_status_t>>(channels::CONTROLLER_STATUS, "tracking error [m]");
  }
  std::set<std::string> inputs = {channels::CABLE_STATE};
  if (controller) {
    inputs.insert({channels::TRAJECTORY, channels::CONTROL_MODE});
    if (!estimator) inputs.insert(channels::POSE_ESTIMATE);
  }

  // Pass 1: the recorded outputs, how much of the inputs the recording lost, and where
  // each live stage joined the run. A process that starts after the simulator misses its
  // first samples (lockstep re-sends an unanswered CABLE_STATE), which the recorder has:
  // a stage is started at the CABLE_STATE behind its first recorded output, as live.
  runlog::ChannelAccounting accounting;
  std::int64_t first_ts = -1, last_ts = 0, index = 0;
  std::map<std::int64_t, std::int64_t> last_state_index;   // CABLE_STATE utime -> its last event index
  std::int64_t estimator_join = -1, controller_join = -1;
  std::set<std::int64_t> recorded_estimates;   // sensor_utime of every recorded POSE_ESTIMATE
  std::int64_t first_state_utime = INT64_MAX, last_state_utime = INT64_MIN;
  cable_state_t state;
  pose_estimate_t estimate;
  cable_cmd_t cmd;
  run_marker_t marker;
  std::string run_cable_model;
  const auto joinAt = [&](std::int64_t sensor_utime) {
    const auto it = last_state_index.find(sensor_utime);
    return it == last_state_index.end() ? std::int64_t{0} : it->second;
  };
  result.events = runlog::forEachEvent(options.log_path, [&](const lcm::LogEvent& e) {
    if (first_ts < 0) first_ts = e.timestamp;
    last_ts = e.timestamp;
    const auto it = outputs.find(e.channel);
    if (it != outputs.end()) it->second->record(e);
    if (e.channel == channels::CABLE_STATE) {
      const bool ok = runlog::decodeEvent(e, state);
      accounting.add(e, ok, ok ? state.seq : 0);
      if (ok) {
        last_state_index[state.utime] = index;
        first_state_utime = std::min(first_state_utime, state.utime);
        last_state_utime = std::max(last_state_utime, state.utime);
      }
    } else if (e.channel == channels::POSE_ESTIMATE) {
      if (runlog::decodeEvent(e, estimate)) {
        recorded_estimates.insert(estimate.sensor_utime);
        if (estimator_join < 0) estimator_join = joinAt(estimate.sensor_utime);
      }
    } else if (e.channel == channels::CABLE_CMD) {
      if (controller_join < 0 && runlog::decodeEvent(e, cmd)) controller_join = joinAt(cmd.sensor_utime);
    } else if (e.channel == channels::RUN_MARKER && runlog::decodeEvent(e, marker) && !marker.cable_model.empty()) {
      run_cable_model = marker.cable_model;
    }
    ++index;
  });
  result.log_span_s = (last_ts - first_ts) * 1e-6;
  result.sim_span_s = last_state_utime > first_state_utime ? (last_state_utime - first_state_utime) * 1e-6 : 0.0;
  result.inputs_lost = accounting.totalLost();
  if (estimator_join < 0) estimator_join = 0;
  if (controller_join < 0) controller_join = 0;
  config::LcdrConfig config = options.config;
  if (options.cable_model) {
    config::applyCableModel(config, *options.cable_model);
    result.cable_model = std::string(config::toString(*options.cable_model)) + " (--cable-model)";
  } else if (run_cable_model == "ideal" || run_cable_model == "elastic") {
    config::applyCableModel(config, run_cable_model == "ideal" ? config::CableModel::kIdeal
                                                                   : config::CableModel::kElastic);
    result.cable_model = run_cable_model + " (the run's, from RUN_MARKER)";
  } else {
    result.cable_model = std::string("as configured (compensate_stretch: ") +
                         (config.estimator.compensate_stretch ? "true" : "false") + ")";
  }
  // Refuse an unusable config before anything is written.
  if (estimator) estimation::Estimator probe(config);

  // Pass 2: each stage on an in-process bus of its own, fed event by event from its join
  // point. With both stages, an estimate is handed to the controller where the recorded
  // estimate arrived live (its POSE_ESTIMATE event), not at once: a TRAJECTORY or
  // CONTROL_MODE recorded between a CABLE_STATE and its estimate reached the live
  // controller first, and must here too. (An estimate whose recorded copy was lost goes at
  // the next CABLE_STATE.)
  lcmio::Node estimator_bus("replay-estimator", "memq://");
  lcmio::Node controller_bus("replay-controller", "memq://");
  std::unique_ptr<estimation::EstimatorNode> estimator_node;
  std::unique_ptr<control::ControllerNode> controller_node;

  std::unique_ptr<lcm::LogFile> out;
  if (!options.out_log.empty()) {
    out = std::make_unique<lcm::LogFile>(options.out_log, "w");
    if (!out->good()) throw LogError("cannot write the log " + options.out_log);
  }
  std::map<std::int64_t, std::vector<std::uint8_t>> pending_estimates;   // sensor_utime -> encoded
  std::vector<std::unique_ptr<Capture>> captures;
  for (auto& kv : outputs) {
    auto c = std::make_unique<Capture>();
    c->channel = kv.second.get();
    c->out = out.get();
    c->name = kv.first;
    if (kv.first == channels::POSE_ESTIMATE) {
      if (controller) c->pending = &pending_estimates;
      estimator_bus.lcm().subscribe(kv.first, &Capture::handle, c.get());
    } else {
      controller_bus.lcm().subscribe(kv.first, &Capture::handle, c.get());
    }
    captures.push_back(std::move(c));
  }
  result.estimator_join_index = estimator ? estimator_join : -1;
  result.controller_join_index = controller ? controller_join : -1;

  const auto drain = [](lcmio::Node& bus) {
    while (bus.lcm().handleTimeout(0) > 0) {
    }
  };
  // Hands the pending estimates up to `up_to` (sensor time) to the controller: those whose
  // recorded copy exists only when `recorded_ok`.
  const auto deliver = [&](std::int64_t up_to, bool include_recorded) {
    for (auto it = pending_estimates.begin(); it != pending_estimates.end() && it->first <= up_to;) {
      if (!include_recorded && recorded_estimates.count(it->first)) {
        ++it;
        continue;
      }
      if (controller_node) {
        controller_bus.lcm().publish(channels::POSE_ESTIMATE, it->second.data(),
                                     static_cast<unsigned>(it->second.size()));
        drain(controller_bus);
      }
      it = pending_estimates.erase(it);
    }
  };

  const double span = std::max<double>(1.0, static_cast<double>(last_ts - first_ts));
  double next_progress = 0.1;
  index = 0;
  runlog::forEachEvent(options.log_path, [&](const lcm::LogEvent& e) {
    const std::int64_t i = index++;
    if (estimator && !estimator_node && i >= estimator_join)
      estimator_node = std::make_unique<estimation::EstimatorNode>(config, estimator_bus);
    if (controller && !controller_node && i >= controller_join)
      controller_node = std::make_unique<control::ControllerNode>(config, controller_bus);
    for (auto& c : captures) c->cause = &e;
    if (estimator && controller && e.channel == channels::POSE_ESTIMATE) {
      // Where the live controller got estimate k: hand it the replayed one now.
      if (runlog::decodeEvent(e, estimate)) deliver(estimate.sensor_utime, true);
      return;
    }
    if (outputs.count(e.channel)) return;   // replaced by the replay's own
    if (out) {
      lcm::LogEvent copy = e;
      out->writeEvent(&copy);
    }
    if (!inputs.count(e.channel)) return;
    if (e.channel == channels::CABLE_STATE) {
      if (estimator && controller && runlog::decodeEvent(e, state)) deliver(state.utime - 1, false);
      if (controller_node) {
        controller_bus.lcm().publish(e.channel, e.data, static_cast<unsigned>(e.datalen));
        drain(controller_bus);
      }
      if (estimator_node) {
        estimator_bus.lcm().publish(e.channel, e.data, static_cast<unsigned>(e.datalen));
        drain(estimator_bus);
      }
      if (controller_node || estimator_node) ++result.inputs_fed;
    } else if (controller_node) {   // TRAJECTORY, CONTROL_MODE, and POSE_ESTIMATE when only the controller replays
      controller_bus.lcm().publish(e.channel, e.data, static_cast<unsigned>(e.datalen));
      drain(controller_bus);
      ++result.inputs_fed;
    }
    if (options.progress && (e.timestamp - first_ts) / span >= next_progress) {
      options.progress((e.timestamp - first_ts) / span);
      next_progress += 0.1;
    }
  });
  deliver(INT64_MAX, true);   // estimates after the last recorded one
  for (auto& kv : outputs) result.outputs.push_back(kv.second->finish());
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

std::string describe(const ReplayResult& r) {
  std::ostringstream o;
  char line[512];
  std::snprintf(line, sizeof line, "%-18s %9s %9s %9s %9s %9s %8s %8s %6s  %s\n", "channel", "recorded", "replayed",
                "compared", "identical", "different", "missing", "extra", "after", "max |difference|");
  o << line;
  for (const auto& c : r.outputs) {
    std::snprintf(line, sizeof line, "%-18s %9lld %9lld %9lld %9lld %9lld %8lld %8lld %6lld  %.6g %s\n", c.channel.c_str(),
                  static_cast<long long>(c.recorded), static_cast<long long>(c.replayed),
                  static_cast<long long>(c.compared), static_cast<long long>(c.identical),
                  static_cast<long long>(c.different), static_cast<long long>(c.missing_in_replay),
                  static_cast<long long>(c.not_in_recording), static_cast<long long>(c.after_recording), c.max_abs_diff,
                  c.quantity.c_str());
    o << line;
  }
  for (const auto& c : r.outputs)
    if (c.first_difference_utime >= 0) {
      std::snprintf(line, sizeof line, "%s: first difference at sensor time %.6f s\n", c.channel.c_str(),
                    c.first_difference_utime * 1e-6);
      o << line;
    }
  if (r.inputs_lost > 0) {
    std::snprintf(line, sizeof line,
                  "note: the recording lost %lld CABLE_STATE messages: the replay saw less than the live stages\n",
                  static_cast<long long>(r.inputs_lost));
    o << line;
  }
  o << "estimator cable model: " << r.cable_model << "\n";
  if (r.estimator_join_index >= 0) o << "estimator joined at event " << r.estimator_join_index << "\n";
  if (r.controller_join_index >= 0) o << "controller joined at event " << r.controller_join_index << "\n";
  std::snprintf(line, sizeof line,
                "%lld inputs replayed in %.2f s: %.1fx real time (%.2f s of sensor time; the recording took %.2f s)\n",
                static_cast<long long>(r.inputs_fed), r.wall_s, r.wall_s > 0 ? r.sim_span_s / r.wall_s : 0.0,
                r.sim_span_s, r.log_span_s);
  o << line;
  o << "(missing: recorded, not replayed; extra: replayed, not in the recording; after: replayed answers to\n"
       " samples the live run was stopped before answering, not counted as differences)\n";
  o << (r.identical() ? "outputs identical\n" : "outputs differ\n");
  return o.str();
}

}  // namespace lcdr::replay
