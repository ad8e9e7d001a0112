#include "lcdr/composition/composition.h"

#include <chrono>
#include <ctime>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/control/controller_node.h"
#include "lcdr/estimation/estimator.h"
#include "lcdr/estimation/estimator_node.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/planning/planner_node.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/simulator/simulator_node.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::composition {
namespace {

using scenario::Mission;

struct Message {
  std::string channel;
  std::vector<std::uint8_t> data;
};

// Collects what a bus's node publishes (a raw subscription on the node's own memq bus).
struct Capture {
  std::deque<Message>* queue = nullptr;
  void handle(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const auto* bytes = static_cast<const std::uint8_t*>(rbuf->data);
    queue->push_back({channel, std::vector<std::uint8_t>(bytes, bytes + rbuf->data_size)});
  }
};

void drain(lcmio::Node& bus) {
  while (bus.lcm().handleTimeout(0) > 0) {
  }
}

template <class Msg>
bool decode(const Message& m, Msg& out) {
  try {
    return out.decode(m.data.data(), 0, static_cast<int>(m.data.size())) >= 0;
  } catch (const std::exception&) {
    return false;
  }
}

class Composition {
 public:
  explicit Composition(const CompositionOptions& options)
      : options_(options),
        chain_config_(options.config),
        sim_bus_("sim", "memq://"),
        estimator_bus_("estimator", "memq://"),
        controller_bus_("controller", "memq://"),
        planner_bus_("planner", "memq://"),
        run_bus_("run", "memq://") {
    const scenario::Scenario& sc = options.scenario;
    // As lcdr-launch starts them for lcdr-run: the simulator, the estimator and the controller
    // are told the scenario's cable model (--cable-model), the planner reads the config as it is.
    config::LcdrConfig estimator_config = chain_config_;
    config::applyCableModel(estimator_config, sc.cable_model);
    simulator::SimOptions so;
    so.mode = simulator::TimeMode::kLockstep;
    so.cable_model = sc.cable_model;
    so.duration_s = 0.0;
    so.start_pos = sc.start_pos_m;
    so.initial = physics::InitialTensions::kStatic;
    so.lockstep_timeout_ms = options.sim_config.sim.lockstep_timeout_ms;
    sim_ = std::make_unique<simulator::SimulatorNode>(options.sim_config, so, sim_bus_);
    estimator_ = std::make_unique<estimation::EstimatorNode>(estimator_config, estimator_bus_);
    controller_ = std::make_unique<control::ControllerNode>(estimator_config, controller_bus_);
    planning::PlannerNodeOptions po;
    po.first_trajectory_id = 1;
    planner_ = std::make_unique<planning::PlannerNode>(chain_config_, planner_bus_, po);

    capture_.queue = &queue_;
    const auto outputs = [&](lcmio::Node& bus, std::initializer_list<const char*> chans) {
      for (const char* c : chans) bus.lcm().subscribe(c, &Capture::handle, &capture_);
    };
    outputs(sim_bus_, {channels::CABLE_STATE, channels::SIM_TRUTH, channels::HEARTBEAT});
    outputs(estimator_bus_, {channels::POSE_ESTIMATE, channels::HEARTBEAT});
    outputs(controller_bus_, {channels::CABLE_CMD, channels::CONTROLLER_STATUS, channels::HEARTBEAT});
    outputs(planner_bus_, {channels::TRAJECTORY, channels::PLANNER_STATUS, channels::HEARTBEAT});
    outputs(run_bus_, {channels::MISSION_REQUEST, channels::SIM_DISTURBANCE, channels::RUN_MARKER});
    routes_[channels::CABLE_STATE] = {&controller_bus_, &estimator_bus_};
    routes_[channels::POSE_ESTIMATE] = {&controller_bus_, &planner_bus_};
    routes_[channels::CABLE_CMD] = {&sim_bus_};
    routes_[channels::CONTROLLER_STATUS] = {&planner_bus_};
    routes_[channels::TRAJECTORY] = {&controller_bus_};
    routes_[channels::CONTROL_MODE] = {&controller_bus_};
    routes_[channels::MISSION_REQUEST] = {&planner_bus_};
    routes_[channels::SIM_DISTURBANCE] = {&sim_bus_};

    if (!options.log_path.empty()) {
      log_ = std::make_unique<lcm::LogFile>(options.log_path, "w");
      if (!log_->good()) throw std::runtime_error("cannot write the log " + options.log_path);
    }
    marker_.scenario = sc.name;
    marker_.cable_model = config::toString(sc.cable_model);
  }

  CompositionResult run() {
    const auto wall_start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    const scenario::Scenario& sc = options_.scenario;
    mark(run_marker_t::EVENT_START);
    sim_->start();
    pump();
    enum class Phase { kWaitChain, kWaitAnswer, kRunning, kDone } phase = Phase::kWaitChain;
    std::int64_t run_end = 0;
    const auto max_utime = static_cast<std::int64_t>(options_.max_sim_s * 1e6);
    while (phase != Phase::kDone) {
      if (latest_utime_ > max_utime) {
        result_.exit_code = 2;
        result_.message = "no end after " + std::to_string(options_.max_sim_s) + " s of sim time";
        break;
      }
      const double t_sim = latest_utime_ < 0 ? 0.0 : latest_utime_ * 1e-6;
      switch (phase) {
        case Phase::kWaitChain: {
          const bool due = options_.mission_utime ? latest_utime_ >= *options_.mission_utime : t_sim >= sc.settle_s;
          if (due) {
            mission_request_t req = scenario::missionMessage(sc.mission, 1);
            req.utime = latest_utime_;
            run_bus_.publish(channels::MISSION_REQUEST, req);
            pump();
            phase = Phase::kWaitAnswer;
          }
          break;
        }
        case Phase::kWaitAnswer:
          if (answer_ && answer_->status == planner_status_t::STATUS_REJECTED) {
            result_.exit_code = 1;
            result_.message = "mission rejected: " + answer_->reason;
            phase = Phase::kDone;
            continue;
          }
          if (answer_ && traj_ && traj_->trajectory_id == answer_->active_trajectory_id) {
            double duration = 0.0;
            for (const auto& s : traj_->segments) duration += s.duration_s;
            const std::int64_t traj_start = traj_->start_utime;
            const std::int64_t traj_end = traj_start + static_cast<std::int64_t>(duration * 1e6);
            run_end = traj_end + static_cast<std::int64_t>(sc.after_s * 1e6);
            result_.trajectory_start_utime = traj_start;
            result_.trajectory_end_utime = traj_end;
            if (sc.disturbance) {
              const scenario::Disturbance& d = *sc.disturbance;
              const double at =
                  d.at_beta_rad ? scenario::circleTimeAtBeta(*d.at_beta_rad, sc.mission.duration_s) : *d.at_s;
              // A circle mission may begin with a move to the circle's start (as lcdr-run).
              const double circle_start =
                  sc.mission.kind == Mission::Kind::kCircle ? duration - sc.mission.duration_s : 0.0;
              const std::int64_t at_utime = traj_start + static_cast<std::int64_t>((circle_start + at) * 1e6);
              result_.disturbance_utime = at_utime;
              sim_disturbance_t dist{};
              dist.utime = latest_utime_;
              dist.start_utime = at_utime;
              dist.duration_s = d.duration_s;
              for (int i = 0; i < 3; ++i) dist.force_n[i] = d.force_n[i];
              run_bus_.publish(channels::SIM_DISTURBANCE, dist);
              marker_.has_disturbance = true;
              marker_.disturbance_utime = at_utime;
            }
            marker_.request_id = 1;
            marker_.window_start_utime = traj_start;
            marker_.window_end_utime = sc.disturbance ? run_end : traj_end;
            mark(run_marker_t::EVENT_WINDOW);
            pump();
            phase = Phase::kRunning;
            continue;
          }
          break;
        case Phase::kRunning:
          if (latest_utime_ >= run_end) {
            phase = Phase::kDone;
            continue;
          }
          break;
        case Phase::kDone:
          continue;
      }
      sim_->advance();
      pump();
    }
    mark(run_marker_t::EVENT_END);
    pump();
    result_.steps = sim_->stats().steps;
    result_.sim_s = result_.steps * sim_->stats().control_period_s;
    result_.missed_deadlines = sim_->stats().missed_deadlines;
    result_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    result_.cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    if (result_.exit_code == 0 && result_.message.empty()) {
      result_.message = "ran " + std::to_string(result_.sim_s) + " s of sim time";
    }
    return result_;
  }

 private:
  void mark(std::int8_t event) {
    marker_.event = event;
    marker_.utime = latest_utime_;
    run_bus_.publish(channels::RUN_MARKER, marker_);
  }

  // Routes everything published until nothing moves (first in, first out). Only the
  // simulator and the runner publish outside a handler (the others answer what they are
  // given), and the planner plans queued requests in spinOnce(): once the queue is empty.
  // (Each memq handle costs system calls: buses are drained only where something can wait.)
  void pump() {
    drain(sim_bus_);
    drain(run_bus_);
    route();
    if (!held_.empty() && (!options_.trajectory_utime || latest_utime_ >= *options_.trajectory_utime)) {
      for (Message& m : held_) deliver(m);
      held_.clear();
      route();
    }
    if (request_routed_) {
      request_routed_ = false;
      planner_->spinOnce(0);
      drain(planner_bus_);
      route();
    }
  }

  void route() {
    while (!queue_.empty()) {
      Message m = std::move(queue_.front());
      queue_.pop_front();
      observe(m);
      if (log_) {
        lcm::LogEvent e{};
        e.timestamp = latest_utime_ < 0 ? 0 : latest_utime_;
        e.channel = m.channel;
        e.datalen = static_cast<std::int32_t>(m.data.size());
        e.data = m.data.data();
        log_->writeEvent(&e);
        ++result_.messages_logged;
      }
      if (m.channel == channels::TRAJECTORY && options_.trajectory_utime && latest_utime_ < *options_.trajectory_utime) {
        held_.push_back(std::move(m));
        continue;
      }
      deliver(m);
    }
  }

  void deliver(const Message& m) {
    const auto it = routes_.find(m.channel);
    if (it == routes_.end()) return;
    for (lcmio::Node* bus : it->second) {
      bus->lcm().publish(m.channel, m.data.data(), static_cast<unsigned>(m.data.size()));
      drain(*bus);
    }
    if (m.channel == channels::MISSION_REQUEST) request_routed_ = true;
  }

  // What lcdr-run's own subscriptions see.
  void observe(const Message& m) {
    if (m.channel == channels::CABLE_STATE) {
      if (decode(m, state_)) latest_utime_ = std::max(latest_utime_, state_.utime);
    } else if (m.channel == channels::PLANNER_STATUS) {
      planner_status_t p;
      if (decode(m, p) && p.request_id == 1 &&
          (p.status == planner_status_t::STATUS_ACCEPTED || p.status == planner_status_t::STATUS_REJECTED)) {
        answer_ = p;
      }
    } else if (m.channel == channels::TRAJECTORY) {
      trajectory_t t;
      if (decode(m, t) && (!traj_ || traj_->trajectory_id != t.trajectory_id)) traj_ = t;
    } else if (m.channel == channels::POSE_ESTIMATE) {
      if (decode(m, estimate_)) {
        ++result_.estimates;
        if (estimate_.health == pose_estimate_t::HEALTH_DEGRADED) ++result_.estimates_degraded;
        if (estimate_.health == pose_estimate_t::HEALTH_LOST) ++result_.estimates_lost;
      }
    }
  }

  CompositionOptions options_;
  config::LcdrConfig chain_config_;
  lcmio::Node sim_bus_, estimator_bus_, controller_bus_, planner_bus_, run_bus_;
  std::unique_ptr<simulator::SimulatorNode> sim_;
  std::unique_ptr<estimation::EstimatorNode> estimator_;
  std::unique_ptr<control::ControllerNode> controller_;
  std::unique_ptr<planning::PlannerNode> planner_;
  Capture capture_;
  std::deque<Message> queue_;
  std::vector<Message> held_;   // TRAJECTORY held back (CompositionOptions::trajectory_utime)
  std::map<std::string, std::vector<lcmio::Node*>> routes_;
  std::unique_ptr<lcm::LogFile> log_;
  run_marker_t marker_{};
  std::int64_t latest_utime_ = -1;
  bool request_routed_ = false;
  std::optional<planner_status_t> answer_;
  std::optional<trajectory_t> traj_;
  cable_state_t state_;
  pose_estimate_t estimate_;
  CompositionResult result_;
};

}  // namespace

CompositionOptions scenarioOptions(const std::string& scenario_path, const std::string& chain_config_path,
                                   const std::string& sim_config_path, const std::string& default_config_path) {
  CompositionOptions o;
  o.scenario = scenario::loadScenario(scenario_path);
  if (!o.scenario.process_faults.empty()) {
    throw config::ConfigError(scenario_path + ": process_faults need processes: use a deployment manifest, not an in-process run");
  }
  const std::string chain = !chain_config_path.empty()       ? chain_config_path
                            : !o.scenario.config_path.empty() ? o.scenario.config_path
                                                              : default_config_path;
  o.config = config::loadConfig(chain);
  o.sim_config = sim_config_path.empty() ? o.config : config::loadConfig(sim_config_path);
  if (o.scenario.encoder_fault) o.sim_config.sim.encoder_fault = o.scenario.encoder_fault;
  return o;
}

CompositionResult runComposition(const CompositionOptions& options) {
  Composition composition(options);
  return composition.run();
}

}  // namespace lcdr::composition
