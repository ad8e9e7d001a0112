// What every LCDR process needs around LCM: the deployment URL, safe typed
// subscriptions, per-channel sequence numbers, counters, HEARTBEAT, an event loop
// that polls the LCM file descriptor, and SIGINT/SIGTERM handling.
//
// Safety: lcm-gen 1.3.1's decode() can throw (e.g. std::length_error on a negative
// array count), and an exception escaping an lcm::LCM handler unwinds through LCM's C
// code. Node therefore subscribes raw and decodes inside try/catch: a malformed message
// is counted ("decode_errors") and reported, and the process keeps running.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/heartbeat_t.hpp"

namespace lcdr::lcmio {

/// The LCM URL: `explicit_url` if not empty, else $LCM_DEFAULT_URL, else the project
/// default (loopback multicast, ttl=0: nothing leaves the host).
std::string lcmUrl(const std::string& explicit_url = "");

/// Wall-clock time in microseconds since the epoch.
std::int64_t wallUtime();

/// Monotonic time in microseconds (for pacing and timeouts).
std::int64_t monotonicUtime();

/// The host name (gethostname), "unknown" if it cannot be read.
std::string hostName();

/// "<boot id>:<pid>:<start time us>": unique for this process start on any host (the kernel's
/// boot id tells apart two hosts, and one host's boots, whose pids coincide).
std::string makeInstanceId();

/// The scheduling this process runs with, as the kernel reports it.
struct SchedulingInfo {
  std::int8_t policy = heartbeat_t::POLICY_OTHER;   ///< heartbeat_t::POLICY_*
  std::int16_t priority = 0;
  std::int64_t cpu_mask = 0;                        ///< bit i = CPU i
  bool memory_locked = false;                       ///< VmLck > 0 in /proc/self/status
};
SchedulingInfo currentScheduling();

/// Installs SIGINT/SIGTERM handlers that set a flag (and SIGPIPE ignore).
void installStopSignals();
bool stopRequested();
void requestStop();

/// Named monotonic counters with stable addresses, reported in HEARTBEAT.
class Counters {
 public:
  /// The counter `name`, created at 0 on first use. The reference stays valid.
  std::int64_t& operator[](const std::string& name);
  std::int64_t value(const std::string& name) const;
  const std::deque<std::pair<std::string, std::int64_t>>& all() const { return counters_; }

 private:
  std::deque<std::pair<std::string, std::int64_t>> counters_;
};

class Node {
 public:
  /// Throws std::runtime_error if LCM cannot be initialised on `url`.
  Node(std::string name, const std::string& url);

  const std::string& name() const { return name_; }
  const std::string& url() const { return url_; }
  lcm::LCM& lcm() { return lcm_; }
  Counters& counters() { return counters_; }

  /// Subscribes with decoding inside try/catch. `handler(msg)` is called for each
  /// message that decodes; the counter "rx_<channel>" counts them.
  template <class Msg>
  void subscribe(const std::string& channel, std::function<void(const Msg&)> handler) {
    std::int64_t& rx = counters_["rx_" + channel];
    std::int64_t& bad = counters_["decode_errors"];
    auto sub = std::make_unique<RawHandler>();
    // One message object per subscription, decoded into again and again: its arrays keep
    // their capacity, so a steady stream of messages allocates nothing here.
    auto buffer = std::make_shared<Msg>();
    sub->fn = [this, channel, handler, &rx, &bad, buffer](const lcm::ReceiveBuffer* rbuf) {
      Msg& msg = *buffer;
      int ok = -1;
      try {
        ok = msg.decode(rbuf->data, 0, rbuf->data_size);
      } catch (const std::exception& e) {
        ok = -1;
      }
      if (ok < 0) {
        ++bad;
        setError("could not decode a message on " + channel);
        return;
      }
      ++rx;
      handler(msg);
    };
    lcm_.subscribe(channel, &RawHandler::handle, sub.get());
    handlers_.push_back(std::move(sub));
  }

  /// Publishes `msg` on `channel`, setting msg.seq to this node's next number for the
  /// channel (0 first). The counter "tx_<channel>" counts them.
  template <class Msg>
  void publish(const std::string& channel, Msg& msg) {
    Channel& c = channel_(channel);
    msg.seq = c.next_seq++;
    lcm_.publish(channel, &msg);
    ++*c.tx;
  }

  /// Heartbeat state (heartbeat_t::STATE_*), and the last error reported.
  void setState(std::int8_t state) { state_ = state; }
  std::int8_t state() const { return state_; }
  void setError(const std::string& error) { last_error_ = error; }
  const std::string& lastError() const { return last_error_; }
  /// Real-time settings that were asked for and not obtained (reported in HEARTBEAT).
  void setRtWarning(const std::string& warning) { rt_warning_ = warning; }
  const std::string& instanceId() const { return instance_id_; }

  /// Publishes HEARTBEAT now, with `utime` as its time stamp.
  void publishHeartbeat(std::int64_t utime);
  /// Publishes HEARTBEAT if 1/rate_hz of monotonic time has passed since the last one.
  void heartbeatIfDue(std::int64_t utime, double rate_hz);

  /// Waits up to timeout_ms for LCM traffic (poll on the file descriptor) and handles
  /// what arrived. Returns >0 if a message was handled, 0 on timeout or signal, <0 on
  /// error.
  int handle(int timeout_ms);
  /// The same with a microsecond timeout (ppoll), for pacing a 1 kHz loop.
  int handleFor(std::int64_t timeout_us);

 private:
  struct RawHandler {
    std::function<void(const lcm::ReceiveBuffer*)> fn;
    void handle(const lcm::ReceiveBuffer* rbuf, const std::string&) { fn(rbuf); }
  };
  struct Channel {
    std::int64_t next_seq = 0;
    std::int64_t* tx = nullptr;
  };
  Channel& channel_(const std::string& channel);

  std::string name_;
  std::string url_;
  lcm::LCM lcm_;
  Counters counters_;
  std::deque<std::unique_ptr<RawHandler>> handlers_;
  std::map<std::string, Channel> channels_;
  std::int8_t state_ = heartbeat_t::STATE_STARTING;
  std::string last_error_;
  std::string rt_warning_;
  std::string host_;
  std::string instance_id_;
  std::int64_t last_heartbeat_mono_ = 0;
};

}  // namespace lcdr::lcmio
