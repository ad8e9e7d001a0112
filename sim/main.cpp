// lcdr-sim: the physical LCDR (ODE) behind the actuator-layer contract.
// Consumes CABLE_CMD and SIM_DISTURBANCE; publishes CABLE_STATE, SIM_TRUTH, HEARTBEAT.
// With --drives canopen --bus unix:/PATH it is instead six emulated CiA 402 drives on a
// CANopen bus (libs/simulator/drive_sim_node.h): no CABLE_CMD/CABLE_STATE, the drive gateway
// is the master. --sim-config FILE gives the simulated robot a config of its own (mass, EA,
// drum radii, CoM, sensor noise, extra delay ...) while the chain keeps --config. All logic is in libs/physics and libs/simulator; this file parses the
// command line.
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "lcdr/canopen/bus.h"
#include "lcdr/cli/args.h"
#include "lcdr/cli/service.h"
#include "lcdr/config/config.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/simulator/drive_sim_node.h"
#include "lcdr/simulator/simulator_node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-sim: ODE physics simulator of the LCDR cable robot (CABLE_CMD in, CABLE_STATE out)", "lcdr-sim"};
  cli::ServiceArgs args{LCDR_DEFAULT_CONFIG, "", "sim"};
  cli::addServiceOptions(app, args);
  std::string mode = "realtime", cable_model, start_pos = "0,0,-0.4", initial = "static";
  double duration_s = 0.0, lockstep_timeout_ms = 0.0;
  std::string dist_force, dist_torque;
  double dist_start_s = -1.0, dist_duration_s = 0.0;
  app.add_option("--mode", mode, "realtime (paced to the wall clock) or lockstep (wait for each CABLE_CMD)")
      ->check(CLI::IsMember({"realtime", "lockstep"}))
      ->capture_default_str();
  app.add_option("--cable-model", cable_model, "ideal or elastic (default: sim.cable_model of the config)")
      ->check(CLI::IsMember({"ideal", "elastic"}));
  app.add_option("--duration", duration_s, "sim time to run [s], 0 = until stopped")->capture_default_str();
  app.add_option("--start-pos", start_pos, "initial platform position X,Y,Z [m] in {O}")->capture_default_str();
  app.add_option("--initial-tensions", initial,
                 "static (start in equilibrium with the static-hold tensions) or zero")
      ->check(CLI::IsMember({"static", "zero"}))
      ->capture_default_str();
  app.add_option("--lockstep-timeout-ms", lockstep_timeout_ms,
                 "lockstep: wait this long for each CABLE_CMD (default: sim.lockstep_timeout_ms)");
  app.add_option("--disturbance-start", dist_start_s, "schedule an external wrench at this sim time [s]");
  app.add_option("--disturbance-duration", dist_duration_s, "its duration [s], 0 = until cleared")
      ->capture_default_str();
  app.add_option("--disturbance-force", dist_force, "its force FX,FY,FZ [N] in {O}");
  app.add_option("--disturbance-torque", dist_torque, "its torque TX,TY,TZ [N m] in {O}");
  std::string sim_config_path;
  app.add_option("--sim-config", sim_config_path,
                 "the simulated robot's own complete config (same schema; empty or absent: the --config file), so the "
                 "robot can differ from the model the control chain uses")
      ->expected(0, 1);   // "--sim-config=" (a manifest's empty SIM_CONFIG): the --config file
  std::string drives = "none", bus, drive_fault = "none";
  app.add_option("--drives", drives,
                 "none (CABLE_CMD in, CABLE_STATE out) or canopen (the winches as CiA 402 drives on --bus)")
      ->check(CLI::IsMember({"none", "canopen"}))
      ->capture_default_str();
  app.add_option("--bus", bus, "with --drives canopen: unix:/PATH (bound here) or socketcan:IFNAME");
  app.add_option("--inject-drive-fault", drive_fault,
                 "with --drives canopen: WINCH:T[:CODE], that winch's drive faults at sim time T, or none")
      ->capture_default_str();
  if (const auto code = cli::parse(app, argc, argv, args)) return *code;
  const bool canopen_drives = drives == "canopen";
  if (canopen_drives && bus.empty()) {
    std::cerr << "lcdr-sim: --drives canopen needs --bus unix:/PATH or socketcan:IFNAME\n";
    return cli::kExitUsage;
  }
  if (canopen_drives) {
    try {
      canopen::parseBusSpec(bus);
    } catch (const canopen::BusError& e) {
      std::cerr << "lcdr-sim: " << e.what() << "\n";
      return cli::kExitUsage;
    }
  }
  if (!canopen_drives && (!bus.empty() || drive_fault != "none")) {
    std::cerr << "lcdr-sim: --bus and --inject-drive-fault need --drives canopen\n";
    return cli::kExitUsage;
  }

  simulator::SimOptions options;
  config::LcdrConfig config;
  try {
    config = config::loadConfig(sim_config_path.empty() ? args.config_path : sim_config_path);
    options.mode = mode == "lockstep" ? simulator::TimeMode::kLockstep : simulator::TimeMode::kRealtime;
    options.cable_model = config.sim.cable_model;
    if (cable_model == "elastic") options.cable_model = config::CableModel::kElastic;
    if (cable_model == "ideal") options.cable_model = config::CableModel::kIdeal;
    options.duration_s = cli::requireFinite(duration_s, "--duration", 0.0);
    options.start_pos = cli::parseVector3(start_pos, "--start-pos");
    options.initial = initial == "zero" ? physics::InitialTensions::kZero : physics::InitialTensions::kStatic;
    options.lockstep_timeout_ms = lockstep_timeout_ms > 0.0
        ? cli::requireFinite(lockstep_timeout_ms, "--lockstep-timeout-ms", 0.0)
        : config.sim.lockstep_timeout_ms;
    if (dist_start_s >= 0.0 || !dist_force.empty() || !dist_torque.empty()) {
      simulator::Disturbance d;
      d.start_s = cli::requireFinite(dist_start_s, "--disturbance-start", 0.0);
      d.duration_s = cli::requireFinite(dist_duration_s, "--disturbance-duration", 0.0);
      if (!dist_force.empty()) d.force_n = cli::parseVector3(dist_force, "--disturbance-force");
      if (!dist_torque.empty()) d.torque_nm = cli::parseVector3(dist_torque, "--disturbance-torque");
      options.disturbance = d;
    }
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-sim: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "lcdr-sim: " << e.what() << "\n";
    return cli::kExitUsage;
  }

  if (canopen_drives) {
    simulator::DriveSimOptions dopt;
    dopt.bus = bus;
    dopt.sim = options;
    try {
      if (drive_fault != "none") {
        dopt.fault = simulator::parseDriveFault(drive_fault, static_cast<int>(config.robot.winches.size()));
      }
      lcmio::installStopSignals();
      lcmio::Node node(args.name, lcmio::lcmUrl(args.lcm_url));
      std::unique_ptr<simulator::DriveSimulatorNode> sim;
      try {
        sim = std::make_unique<simulator::DriveSimulatorNode>(config, dopt, node);
      } catch (const std::invalid_argument& e) {
        std::cerr << "lcdr-sim: " << e.what() << "\n";
        return cli::kExitUsage;
      }
      std::fprintf(stderr, "lcdr-sim: %d CiA 402 drives on %s (SYNC-paced), elastic cables, start (%g, %g, %g), LCM %s\n",
                   static_cast<int>(config.robot.winches.size()), bus.c_str(), options.start_pos.x(),
                   options.start_pos.y(), options.start_pos.z(), node.url().c_str());
      const simulator::SimStats stats = sim->run();
      std::fprintf(stderr, "lcdr-sim: %lld SYNC steps (%.3f s sim) in %.3f s wall, real-time factor %.2f\n",
                   static_cast<long long>(stats.steps), stats.steps * stats.control_period_s, stats.wall_s,
                   stats.realtimeFactor());
    } catch (const std::invalid_argument& e) {
      std::cerr << "lcdr-sim: " << e.what() << "\n";
      return cli::kExitUsage;
    } catch (const std::exception& e) {
      std::cerr << "lcdr-sim: " << e.what() << "\n";
      return cli::kExitRuntime;
    }
    return 0;
  }

  try {
    lcmio::installStopSignals();
    lcmio::Node node(args.name, lcmio::lcmUrl(args.lcm_url));
    simulator::SimulatorNode sim(config, options, node);
    std::fprintf(stderr, "lcdr-sim: %s, %s cables, start (%g, %g, %g), on %s\n", mode.c_str(),
                 config::toString(options.cable_model), options.start_pos.x(), options.start_pos.y(),
                 options.start_pos.z(), node.url().c_str());
    const simulator::SimStats stats = sim.run();
    const auto& c = sim.contract();
    const auto all = sim.latency().sinceStart(), win = sim.latency().window();
    std::fprintf(stderr,
                 "lcdr-sim: %lld steps (%.3f s sim) in %.3f s wall, real-time factor %.2f, "
                 "%lld missed deadlines, %lld rejected commands, %lld overruns\n",
                 static_cast<long long>(stats.steps), stats.steps * stats.control_period_s, stats.wall_s,
                 stats.realtimeFactor(), static_cast<long long>(stats.missed_deadlines),
                 static_cast<long long>(c.rejected()), static_cast<long long>(stats.overruns));
    std::fprintf(stderr,
                 "lcdr-sim: actuator: %lld missed steps, %lld late commands, %lld out of order, %lld refused, "
                 "%lld watchdog holds, %lld safe stops; latency CABLE_STATE->CABLE_CMD (monotonic clock, %lld pairs): "
                 "latency_p50_us %lld latency_p99_us %lld latency_max_us %lld; last %lld: p50 %lld p99 %lld max %lld us\n",
                 static_cast<long long>(c.missedSteps()), static_cast<long long>(c.lateCommands()),
                 static_cast<long long>(c.outOfOrder()), static_cast<long long>(c.refused()),
                 static_cast<long long>(c.watchdogHolds()), static_cast<long long>(c.safeStops()),
                 static_cast<long long>(all.count), static_cast<long long>(all.p50_us),
                 static_cast<long long>(all.p99_us), static_cast<long long>(all.max_us),
                 static_cast<long long>(win.count), static_cast<long long>(win.p50_us),
                 static_cast<long long>(win.p99_us), static_cast<long long>(win.max_us));
  } catch (const std::exception& e) {
    std::cerr << "lcdr-sim: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  return 0;
}
