#include "lcdr/lcmio/node.h"

#include <poll.h>
#include <sched.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "lcdr/channels.h"
#include "lcdr/lcmio/realtime.h"

namespace lcdr::lcmio {
namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop.store(true); }

}  // namespace

std::string lcmUrl(const std::string& explicit_url) {
  if (!explicit_url.empty()) return explicit_url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  if (env != nullptr && env[0] != '\0') return env;
  return kDefaultLcmUrl;
}

std::string withReceiveBuffer(const std::string& url, int bytes) {
  if (url.rfind("udpm://", 0) != 0 || url.find("recv_buf_size=") != std::string::npos) return url;
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=" + std::to_string(bytes);
}

std::int64_t wallUtime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t monotonicUtime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string hostName() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return "unknown";
  return buf;
}

std::string makeInstanceId() {
  std::string boot_id;
  std::ifstream in("/proc/sys/kernel/random/boot_id");
  if (!(in >> boot_id)) boot_id = "no-boot-id";
  return boot_id + ":" + std::to_string(::getpid()) + ":" + std::to_string(wallUtime());
}

SchedulingInfo currentScheduling() {
  SchedulingInfo info;
  const int policy = ::sched_getscheduler(0);
  if (policy >= 0) info.policy = static_cast<std::int8_t>(policy & ~SCHED_RESET_ON_FORK);
  sched_param param{};
  if (::sched_getparam(0, &param) == 0) info.priority = static_cast<std::int16_t>(param.sched_priority);
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof set, &set) == 0) {
    for (int cpu = 0; cpu < 64; ++cpu) {
      if (CPU_ISSET(cpu, &set)) info.cpu_mask |= std::int64_t{1} << cpu;
    }
  }
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmLck:") {
      long kib = 0;
      status >> kib;
      info.memory_locked = kib > 0;
      break;
    }
    status.ignore(1 << 12, '\n');
  }
  return info;
}

void installStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

bool stopRequested() { return g_stop.load(); }
void requestStop() { g_stop.store(true); }

std::int64_t& Counters::operator[](const std::string& name) {
  for (auto& c : counters_) {
    if (c.first == name) return c.second;
  }
  counters_.emplace_back(name, 0);
  return counters_.back().second;
}

std::int64_t Counters::value(const std::string& name) const {
  for (const auto& c : counters_) {
    if (c.first == name) return c.second;
  }
  return 0;
}

Node::Node(std::string name, const std::string& url)
    : name_(std::move(name)),
      url_(url),
      lcm_(withReceiveBuffer(url, kNodeReceiveBufferBytes)),
      host_(hostName()),
      instance_id_(makeInstanceId()) {
  if (!lcm_.good()) throw std::runtime_error(name_ + ": cannot open LCM on '" + url + "'");
  counters_["decode_errors"];
  // The real-time request of a launcher or systemd unit (memory locking is done here).
  rt_warning_ = realtimeStartup(name_);
}

Node::Channel& Node::channel_(std::string_view channel) {
  auto it = channels_.find(channel);
  if (it == channels_.end()) {
    const std::string name(channel);
    it = channels_.emplace(name, Channel{}).first;
    it->second.name = name;
    it->second.tx = &counters_["tx_" + name];
  }
  return it->second;
}

void Node::publishHeartbeat() {
  heartbeat_t hb{};
  hb.utime = wallUtime();   // the one clock rule for HEARTBEAT (node.h)
  hb.name = name_;
  hb.pid = static_cast<std::int32_t>(::getpid());
  hb.state = state_;
  hb.num_counters = static_cast<std::int16_t>(counters_.all().size());
  for (const auto& c : counters_.all()) {
    hb.counter_names.push_back(c.first);
    hb.counter_values.push_back(c.second);
  }
  hb.last_error = last_error_;
  hb.host = host_;
  hb.instance_id = instance_id_;
  const SchedulingInfo sched = currentScheduling();
  hb.sched_policy = sched.policy;
  hb.sched_priority = sched.priority;
  hb.cpu_mask = sched.cpu_mask;
  hb.memory_locked = sched.memory_locked;
  hb.rt_warning = rt_warning_;
  publish(channels::HEARTBEAT, hb);
  last_heartbeat_mono_ = monotonicUtime();
}

void Node::heartbeatIfDue(double rate_hz) {
  const std::int64_t period_us = static_cast<std::int64_t>(1e6 / rate_hz);
  if (monotonicUtime() - last_heartbeat_mono_ >= period_us) publishHeartbeat();
}

int Node::handle(int timeout_ms) { return handleFor(static_cast<std::int64_t>(timeout_ms) * 1000); }

int Node::handleFor(std::int64_t timeout_us) {
  pollfd pfd{};
  pfd.fd = lcm_.getFileno();
  pfd.events = POLLIN;
  if (timeout_us < 0) timeout_us = 0;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout_us / 1000000);
  ts.tv_nsec = static_cast<long>((timeout_us % 1000000) * 1000);
  const int ready = ::ppoll(&pfd, 1, &ts, nullptr);
  if (ready < 0) return errno == EINTR ? 0 : -1;
  if (ready == 0) return 0;
  return lcm_.handle() == 0 ? 1 : -1;
}

NodeLoop::NodeLoop(Node& node, double heartbeat_rate_hz, std::int64_t idle_wait_us)
    : node_(node), heartbeat_rate_hz_(heartbeat_rate_hz), idle_wait_us_(idle_wait_us) {
  if (!std::isfinite(heartbeat_rate_hz) || heartbeat_rate_hz <= 0.0) {
    throw std::invalid_argument("NodeLoop: heartbeat_rate_hz must be finite and > 0, got " +
                                std::to_string(heartbeat_rate_hz));
  }
  if (idle_wait_us <= 0) {
    throw std::invalid_argument("NodeLoop: idle_wait_us must be > 0, got " + std::to_string(idle_wait_us));
  }
}

void NodeLoop::watch(std::function<int()> fd, std::function<void()> on_ready) {
  if (!fd || !on_ready) throw std::invalid_argument("NodeLoop::watch: fd and on_ready must be callable");
  watched_.push_back({std::move(fd), std::move(on_ready)});
}

int NodeLoop::waitUntil(std::int64_t deadline_mono_us) {
  ++wakeups_;
  if (watched_.empty()) {
    const std::int64_t wait_us =
        deadline_mono_us == kNoDeadline ? idle_wait_us_ : deadline_mono_us - monotonicUtime();
    const int r = node_.handleFor(wait_us);
    if (r < 0) node_.setError("LCM handle failed");
    return r;
  }
  // LCM's descriptor last; a fixed-size array: this runs at 1 kHz and allocates nothing.
  constexpr std::size_t kMaxFds = 8;
  pollfd fds[kMaxFds] = {};
  std::size_t slot[kMaxFds] = {};
  std::size_t n = 0;
  for (std::size_t i = 0; i < watched_.size() && n + 1 < kMaxFds; ++i) {
    const int fd = watched_[i].fd();
    if (fd < 0) continue;
    fds[n] = {fd, POLLIN, 0};
    slot[n++] = i;
  }
  const std::size_t lcm_index = n;
  fds[n++] = {node_.lcm().getFileno(), POLLIN, 0};
  std::int64_t wait_us = deadline_mono_us == kNoDeadline ? idle_wait_us_ : deadline_mono_us - monotonicUtime();
  if (wait_us < 0) wait_us = 0;
  timespec ts{static_cast<time_t>(wait_us / 1000000), static_cast<long>((wait_us % 1000000) * 1000)};
  const int ready = ::ppoll(fds, static_cast<nfds_t>(n), &ts, nullptr);
  if (ready < 0) {
    if (errno == EINTR) return 0;
    node_.setError("poll failed");
    return -1;
  }
  if (ready == 0) return 0;
  for (std::size_t k = 0; k < lcm_index; ++k) {
    if (fds[k].revents != 0) watched_[slot[k]].on_ready();
  }
  if (fds[lcm_index].revents == 0) return 0;
  if (node_.lcm().handle() != 0) {
    node_.setError("LCM handle failed");
    return -1;
  }
  return 1;
}

void NodeLoop::drain(int max_messages) {
  for (int i = 0; i < max_messages && node_.handleFor(0) > 0; ++i) {
  }
}

void NodeLoop::finish() {
  node_.setState(heartbeat_t::STATE_STOPPING);
  node_.publishHeartbeat();
}

void NodeLoop::spin(const std::function<std::int64_t(std::int64_t)>& work) {
  start();
  std::int64_t due = kNoDeadline;
  while (running()) {
    const std::int64_t idle_end = monotonicUtime() + idle_wait_us_;
    waitUntil(std::min(due, idle_end));
    if (work) due = work(monotonicUtime());
    heartbeatIfDue();
  }
  finish();
}

}  // namespace lcdr::lcmio
