#include "lcdr/launch/recorder.h"

#include <pthread.h>
#include <sched.h>

#include "lcdr/lcmio/node.h"

namespace lcdr::launch {
namespace {

constexpr int kRecorderPriority = 1;   // the lowest real-time priority: never above the chain (recorder.h)

void* probe(void* arg) {
  sched_param p{};
  p.sched_priority = *static_cast<int*>(arg);
  *static_cast<int*>(arg) = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0 ? 1 : 0;
  return nullptr;
}

}  // namespace

bool realtimePriorityAllowed(int priority) {
  if (priority < sched_get_priority_min(SCHED_FIFO) || priority > sched_get_priority_max(SCHED_FIFO)) return false;
  int value = priority;
  pthread_t t;
  if (pthread_create(&t, nullptr, probe, &value) != 0) return false;
  pthread_join(t, nullptr);
  return value == 1;
}

std::string defaultChrt() { return LCDR_CHRT; }

std::string raiseSupervisorPriority(int chain_priority) {
  // One above the recorder (a busy recorder at the same FIFO priority would not yield to it),
  // still below the loop.
  const int priority = recorderPriority(chain_priority) > 0 && chain_priority > kRecorderPriority + 1
                           ? kRecorderPriority + 1
                           : 0;
  if (priority == 0 || (::sched_getscheduler(0) & ~SCHED_RESET_ON_FORK) != SCHED_OTHER) return "";
  sched_param p{};
  p.sched_priority = priority;
  if (::sched_setscheduler(0, SCHED_FIFO | SCHED_RESET_ON_FORK, &p) != 0)
    return "supervisor at normal priority (SCHED_FIFO " + std::to_string(priority) +
           " not allowed): on a loaded host it may miss HEARTBEATs";
  return "supervisor under SCHED_FIFO " + std::to_string(priority) + " (below the loop, children start unchanged)";
}

int recorderPriority(int chain_priority) { return chain_priority >= kRecorderPriority + 1 ? kRecorderPriority : 0; }

RecorderCommand recorderCommand(const std::string& logger, const std::string& lcm_url, const std::string& log_path,
                                const std::string& chrt) {
  return recorderCommand(logger, lcm_url, log_path, chrt, recorderPriority(kRecorderPriority + 1));
}

RecorderCommand recorderCommand(const std::string& logger, const std::string& lcm_url, const std::string& log_path,
                                const std::string& chrt, int priority) {
  RecorderCommand c;
  if (priority > 0 && !chrt.empty() && realtimePriorityAllowed(priority)) {
    c.argv = {chrt, "-f", std::to_string(priority)};
    c.realtime = true;
    c.note = "recorder under SCHED_FIFO priority " + std::to_string(priority) + " (below the chain)";
  } else {
    c.note = priority == 0 ? "recorder at normal priority (the chain has no real-time priority to stay below)"
             : chrt.empty() ? "recorder at normal priority (no chrt)"
                            : "recorder at normal priority (real-time priority not allowed here): a fast run "
                              "may lose messages, which the report counts";
  }
  for (const std::string& a :
       {logger, "--lcm-url=" + lcmio::withReceiveBuffer(lcm_url, kRecorderReceiveBufferBytes), std::string("--force"), std::string("--quiet"),
        std::string("--flush-interval=100"), log_path})
    c.argv.push_back(a);
  return c;
}

}  // namespace lcdr::launch
