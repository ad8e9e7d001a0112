// What every LCDR process needs around LCM: the deployment URL, safe typed
// subscriptions, per-channel sequence numbers, counters, HEARTBEAT, the one event loop
// of every process (NodeLoop), and SIGINT/SIGTERM handling.
//
// The clock rule (docs/architecture.md, "Clocks"): HEARTBEAT.utime is the wall clock
// (wallUtime) in every process. The HEARTBEAT rate is kept on the monotonic clock.
//
// Safety: lcm-gen 1.3.1's decode() can throw (e.g. std::length_error on a negative
// array count), and an exception escaping an lcm::LCM handler unwinds through LCM's C
// code. Node therefore subscribes raw and decodes inside try/catch: a malformed message
// is counted ("decode_errors") and reported, and the process keeps running.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/heartbeat_t.hpp"

namespace lcdr::lcmio {

/// The LCM URL: `explicit_url` if not empty, else $LCM_DEFAULT_URL, else the project
/// default (loopback multicast, ttl=0: nothing leaves the host).
std::string lcmUrl(const std::string& explicit_url = "");

/// `url` with recv_buf_size=`bytes` added (udpm:// URLs without one only; the kernel caps it at
/// net.core.rmem_max, which scripts/setup raises).
std::string withReceiveBuffer(const std::string& url, int bytes);

/// The UDP receive buffer every Node asks for [bytes]. A TRAJECTORY is up to ~1 MB (the 60 s
/// soak's: 912 kB, 15 fragments); in the kernel's default 208 KiB, with the loop's 1 kHz
/// traffic beside it, a fragment was lost on a busy host and with it the mission.
inline constexpr int kNodeReceiveBufferBytes = 4 << 20;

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
  /// channel (0 first). The counter "tx_<channel>" counts them. The encoding goes into the
  /// channel's own buffer (lcm::LCM::publish(msg) would allocate one per message), so a
  /// steady stream of messages allocates nothing here.
  /// The channel is a string_view so that a channels:: constant needs no temporary string.
  template <class Msg>
  void publish(std::string_view channel, Msg& msg) {
    Channel& c = channel_(channel);
    msg.seq = c.next_seq++;
    const int size = msg.getEncodedSize();
    if (c.buffer.size() < static_cast<std::size_t>(size)) c.buffer.resize(static_cast<std::size_t>(size));
    if (size < 0 || msg.encode(c.buffer.data(), 0, size) != size) {
      ++counters_["encode_errors"];
      setError("could not encode a message on " + c.name);
      return;
    }
    lcm_publish(lcm_.getUnderlyingLCM(), c.name.c_str(), c.buffer.data(), static_cast<unsigned>(size));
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

  /// Publishes HEARTBEAT now, stamped with the wall clock.
  void publishHeartbeat();
  /// Publishes HEARTBEAT if 1/rate_hz of monotonic time has passed since the last one.
  void heartbeatIfDue(double rate_hz);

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
    std::string name;
    std::int64_t next_seq = 0;
    std::int64_t* tx = nullptr;
    std::vector<std::uint8_t> buffer;   // the last encoding; keeps its capacity
  };
  Channel& channel_(std::string_view channel);

  std::string name_;
  std::string url_;
  lcm::LCM lcm_;
  Counters counters_;
  std::deque<std::unique_ptr<RawHandler>> handlers_;
  std::map<std::string, Channel, std::less<>> channels_;   // transparent: found by string_view
  std::int8_t state_ = heartbeat_t::STATE_STARTING;
  std::string last_error_;
  std::string rt_warning_;
  std::string host_;
  std::string instance_id_;
  std::int64_t last_heartbeat_mono_ = 0;
};

/// The loop of every LCDR process: wait for LCM traffic (and other file descriptors, e.g. a
/// CAN bus) until a deadline, handle it, do the periodic work, publish HEARTBEAT when it is
/// due, and end on SIGINT/SIGTERM (stopRequested) or stop(), with a last STOPPING HEARTBEAT.
///
/// spin() is the whole loop for a node whose work is "after every wake-up". A node whose
/// pacing is its own (the simulator's lockstep and real-time steps, the drive gateway's
/// cycle) builds its loop from the same parts: start(), waitUntil(), heartbeatIfDue(),
/// running(), finish(). Times are on the monotonic clock (monotonicUtime) in microseconds.
class NodeLoop {
 public:
  /// No deadline: wake only on traffic or after the idle wait.
  static constexpr std::int64_t kNoDeadline = std::numeric_limits<std::int64_t>::max();

  /// heartbeat_rate_hz > 0 and finite; idle_wait_us > 0: the longest spin() sleeps without
  /// traffic. Throws std::invalid_argument naming the bad argument.
  NodeLoop(Node& node, double heartbeat_rate_hz, std::int64_t idle_wait_us = 100000);

  Node& node() { return node_; }

  /// Polls the descriptor fd() returns (none when it is < 0) together with LCM's; on_ready()
  /// is called when it is readable, before LCM's traffic of the same wake-up is handled.
  void watch(std::function<int()> fd, std::function<void()> on_ready);

  /// Waits until deadline_mono_us at the latest (not at all when it has passed) for traffic
  /// on LCM or a watched descriptor, and handles it: the watched ones first, then one LCM
  /// message. Returns >0 if an LCM message was handled, 0 on timeout, a signal or watched
  /// traffic only, <0 on an error (also set as the node's last error).
  int waitUntil(std::int64_t deadline_mono_us);
  /// Handles every LCM message already queued (at most max_messages), without waiting.
  void drain(int max_messages = 100000);

  /// Publishes HEARTBEAT if it is due at the loop's rate.
  void heartbeatIfDue() { node_.heartbeatIfDue(heartbeat_rate_hz_); }
  /// Publishes HEARTBEAT now (the loop starts: the supervisor sees the process at once).
  void start() { node_.publishHeartbeat(); }
  /// STOPPING, and its HEARTBEAT.
  void finish();

  /// Until stop() or a stop signal.
  bool running() const { return !stop_ && !stopRequested(); }
  /// Ends spin() after the current wake-up (without touching the process-wide stop flag).
  void stop() { stop_ = true; }

  /// start(); then, while running(): waitUntil(the earlier of `work`'s deadline and the idle
  /// wait), work(now), heartbeatIfDue(); then finish(). `work` (may be empty) gets the
  /// monotonic time and returns when it wants to run next (kNoDeadline: after the next
  /// traffic or the idle wait).
  void spin(const std::function<std::int64_t(std::int64_t now_mono_us)>& work = {});

  /// Wake-ups so far (waitUntil calls that returned), for tests and figures.
  std::int64_t wakeups() const { return wakeups_; }

 private:
  struct Watched {
    std::function<int()> fd;
    std::function<void()> on_ready;
  };
  Node& node_;
  double heartbeat_rate_hz_;
  std::int64_t idle_wait_us_;
  std::vector<Watched> watched_;
  bool stop_ = false;
  std::int64_t wakeups_ = 0;
};

}  // namespace lcdr::lcmio
