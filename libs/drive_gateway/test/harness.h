// Test harness: the gateway (CANopen master) against six emulated CiA 402 drives over a unix
// SEQPACKET socketpair, cycle by cycle, in one thread (tests of libs/drive_gateway only).
#pragma once

#include <sys/socket.h>

#include <gtest/gtest.h>

#include <atomic>
#include <deque>
#include <memory>
#include <thread>
#include <vector>

#include "lcdr/canopen/bus.h"
#include "lcdr/drive_gateway/drive_gateway.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/simulator/emulated_drive.h"

namespace lcdr::drive_gateway {

using canopen::Bus;
using canopen::Frame;

struct Harness {
  explicit Harness(config::LcdrConfig c) : config(std::move(c)) {
    int fds[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
    master = std::make_unique<Bus>(fds[0], "master");
    slave = std::make_unique<Bus>(fds[1], "slave");
    const auto scaling = cia402::winchScalings(config);
    for (std::size_t w = 0; w < 6; ++w) drives.emplace_back(config.drives.node_ids[w], scaling[w]);
    for (auto& d : drives) d.boot(out);
    flush();
    gateway = std::make_unique<DriveGateway>(config, *master);
    lengths.assign(6, 0.5);
    speeds.assign(6, 0.0);
  }

  void flush() {
    for (const Frame& f : out) slave->write(f);
    out.clear();
  }

  // Drive side: handles every frame waiting on the bus.
  void pumpDrives(std::int64_t wait_us) {
    Frame f;
    while (slave->read(f, wait_us) == Bus::kFrame) {
      wait_us = 0;
      if (canopen::isSync(f)) {
        for (std::size_t w = 0; w < drives.size(); ++w) {
          if (!silent[w]) drives[w].onSync(lengths[w], speeds[w], out);
        }
      } else {
        for (std::size_t w = 0; w < drives.size(); ++w) {
          if (!silent[w]) drives[w].handleFrame(f, out);
        }
      }
      flush();
    }
  }

  void startup() {
    std::atomic<bool> stop{false};
    std::thread t([&] {
      while (!stop) pumpDrives(2000);
    });
    try {
      gateway->startup([](const std::string&) {});
    } catch (...) {
      stop = true;
      t.join();
      throw;
    }
    stop = true;
    t.join();
  }

  // One SYNC cycle at time now (us); returns whether all TPDOs of it came back.
  bool cycle() {
    now += 1000;
    gateway->sendCycle(now);
    pumpDrives(20000);
    for (std::size_t w = 0; w < drives.size(); ++w) {
      if (!silent[w]) drives[w].heartbeatIfDue(now, out);
    }
    flush();
    bool complete = false;
    Frame f;
    while (master->read(f, 2000) == Bus::kFrame) complete = gateway->handleFrame(f, now) || complete;
    return complete;
  }

  cable_cmd_t command(std::int8_t mode, double winch_n) {
    cable_cmd_t c{};
    c.mode = mode;
    c.num_cables = 9;
    c.cable_tension_n.assign(9, winch_n / 2.0);
    for (int k = 6; k < 9; ++k) c.cable_tension_n[static_cast<std::size_t>(k)] = winch_n;
    c.num_winches = 6;
    c.winch_tension_n = {winch_n, winch_n, winch_n, winch_n, winch_n, winch_n};
    c.winch_speed_ff_mps.assign(6, 0.0);
    c.winch_accel_ff_mps2.assign(6, 0.0);
    c.sensor_utime = gateway->cycleUtime();
    return c;
  }

  config::LcdrConfig config;
  std::unique_ptr<Bus> master, slave;
  std::deque<simulator::EmulatedDrive> drives;
  std::vector<Frame> out;
  std::unique_ptr<DriveGateway> gateway;
  std::vector<double> lengths, speeds;
  bool silent[6] = {false, false, false, false, false, false};
  std::int64_t now = lcmio::monotonicUtime();
};

}  // namespace lcdr::drive_gateway
