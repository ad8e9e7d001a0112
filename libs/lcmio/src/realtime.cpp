#include "lcdr/lcmio/realtime.h"

#include <dirent.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "lcdr/lcmio/node.h"

namespace lcdr::lcmio {
namespace {

constexpr int kCapIpcLock = 14;   // linux/capability.h

bool hasCapability(int cap) {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "CapEff:") {
      std::string hex;
      status >> hex;
      return (std::stoull(hex, nullptr, 16) >> cap) & 1u;
    }
    status.ignore(1 << 12, '\n');
  }
  return false;
}

std::string policyText(int policy, int priority) {
  switch (policy) {
    case SCHED_FIFO:
      return "SCHED_FIFO " + std::to_string(priority);
    case SCHED_RR:
      return "SCHED_RR " + std::to_string(priority);
    case SCHED_OTHER:
      return "SCHED_OTHER";
    default:
      return "policy " + std::to_string(policy);
  }
}

std::string maskText(std::int64_t mask) {
  std::string out;
  for (int cpu = 0; cpu < 64; ++cpu)
    if ((mask >> cpu) & 1) out += (out.empty() ? "" : ",") + std::to_string(cpu);
  return out.empty() ? "none" : out;
}

int wholeNumber(const std::string& word, const std::string& value, int lo, int hi) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (value.empty() || used != value.size() || v < lo || v > hi)
    throw std::invalid_argument("LCDR_REALTIME: '" + word + "' needs a whole number in " + std::to_string(lo) + ".." +
                                std::to_string(hi));
  return static_cast<int>(v);
}

}  // namespace

RealtimeRequestEnv parseRealtimeRequest(const std::string& text) {
  RealtimeRequestEnv r;
  std::istringstream in(text);
  std::string word;
  while (in >> word) {
    const std::size_t eq = word.find('=');
    const std::string key = word.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : word.substr(eq + 1);
    if (key == "policy") {
      if (value == "fifo") r.policy = SCHED_FIFO;
      else if (value == "rr") r.policy = SCHED_RR;
      else if (value == "other") r.policy = SCHED_OTHER;
      else if (value == "inherit") r.policy = -1;
      else throw std::invalid_argument("LCDR_REALTIME: '" + word + "': policy must be fifo, rr, other or inherit");
    } else if (key == "priority") {
      r.priority = wholeNumber(word, value, 0, 99);
    } else if (key == "cpus") {
      std::istringstream list(value);
      std::string cpu;
      while (std::getline(list, cpu, ',')) r.cpu_mask |= std::int64_t{1} << wholeNumber(word, cpu, 0, 63);
    } else if (key == "lock_memory") {
      r.lock_memory = wholeNumber(word, value, 0, 1) == 1;
    } else {
      throw std::invalid_argument("LCDR_REALTIME: unknown word '" + word +
                                  "' (valid: policy=, priority=, cpus=, lock_memory=)");
    }
  }
  return r;
}

std::string lockMemory() {
  rlimit limit{};
  ::getrlimit(RLIMIT_MEMLOCK, &limit);
  const bool unlimited = limit.rlim_cur == RLIM_INFINITY || hasCapability(kCapIpcLock);
  const int flags = unlimited ? (MCL_CURRENT | MCL_FUTURE) : MCL_CURRENT;
  const std::string rlimit_text =
      limit.rlim_cur == RLIM_INFINITY ? "unlimited" : std::to_string(limit.rlim_cur / 1024) + " KiB";
  if (::mlockall(flags) != 0) {
    const int e = errno;
    return std::string("mlockall refused (") + std::strerror(e) + "; RLIMIT_MEMLOCK " + rlimit_text +
           ", no CAP_IPC_LOCK: raise LimitMEMLOCK / ulimit -l): memory not locked";
  }
  if (!unlimited)
    return "memory locked without MCL_FUTURE (RLIMIT_MEMLOCK " + rlimit_text +
           ", no CAP_IPC_LOCK): later allocations are not locked";
  return "";
}

namespace {

// The launcher and the systemd units start a process at normal priority with the right to
// raise itself (RLIMIT_RTPRIO, deploy/README.md "Real-time settings"): loading and locking
// 40 MB take 40-60 ms, which at a real-time priority would starve the running loop on the
// same CPU whenever a process (re)starts. Every thread the process has by now (LCM's) is
// raised; those it starts later inherit the policy. A refusal is reported by the comparison
// that follows.
void raiseAllThreads(int policy, int priority) {
  sched_param p{};
  p.sched_priority = priority;
  DIR* dir = ::opendir("/proc/self/task");
  if (dir == nullptr) {
    ::sched_setscheduler(0, policy, &p);
    return;
  }
  while (const dirent* e = ::readdir(dir)) {
    if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
    ::sched_setscheduler(static_cast<pid_t>(std::atoi(e->d_name)), policy, &p);
  }
  ::closedir(dir);
}

}  // namespace

void raiseToRequest() {
  const char* text = std::getenv("LCDR_REALTIME");
  if (text == nullptr || *text == '\0') return;
  try {
    const RealtimeRequestEnv asked = parseRealtimeRequest(text);
    if (asked.policy == SCHED_FIFO || asked.policy == SCHED_RR) raiseAllThreads(asked.policy, asked.priority);
  } catch (const std::invalid_argument&) {
    // reported by applyRealtimeEnvironment
  }
}

std::string applyRealtimeEnvironment() { return applyRealtimeEnvironment(nullptr); }

std::string applyRealtimeEnvironment(void (*before_compare)()) {
  std::string warning;
  const auto add = [&](const std::string& w) { warning += (warning.empty() ? "" : "; ") + w; };
  const char* lock = std::getenv("LCDR_LOCK_MEMORY");
  const bool lock_asked = lock != nullptr && std::string(lock) == "1";
  if (lock_asked) {
    const std::string w = lockMemory();
    if (!w.empty()) add(w);
  }
  if (before_compare != nullptr) before_compare();
  const char* text = std::getenv("LCDR_REALTIME");
  if (text == nullptr || *text == '\0') return warning;
  RealtimeRequestEnv asked;
  try {
    asked = parseRealtimeRequest(text);
  } catch (const std::invalid_argument& e) {
    add(e.what());
    return warning;
  }
  const SchedulingInfo got = currentScheduling();
  if (asked.policy >= 0) {
    const int want_priority = asked.policy == SCHED_OTHER ? 0 : asked.priority;
    if (got.policy != asked.policy || got.priority != want_priority)
      add("asked for " + policyText(asked.policy, want_priority) + ", runs under " +
          policyText(got.policy, got.priority) +
          (asked.policy != SCHED_OTHER ? " (no CAP_SYS_NICE or RLIMIT_RTPRIO too low?)" : ""));
  }
  if (asked.cpu_mask != 0 && got.cpu_mask != asked.cpu_mask)
    add("asked for cpus " + maskText(asked.cpu_mask) + ", runs on cpus " + maskText(got.cpu_mask));
  if (asked.lock_memory && !lock_asked) add("lock_memory asked for in LCDR_REALTIME without LCDR_LOCK_MEMORY=1");
  return warning;
}

const std::string& realtimeStartup(const std::string& name) {
  static std::once_flag once;
  static std::string warning;
  std::call_once(once, [&] {
    warning = applyRealtimeEnvironment(&raiseToRequest);   // locked first, then raised
    if (!warning.empty()) std::cerr << name << ": real-time: WARNING: " << warning << std::endl;
  });
  return warning;
}

}  // namespace lcdr::lcmio
