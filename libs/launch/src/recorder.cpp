#include "lcdr/launch/recorder.h"

#include <pthread.h>
#include <sched.h>

namespace lcdr::launch {
namespace {

constexpr int kRecorderPriority = 5;   // low among real-time priorities; the logger only copies

void* probe(void* arg) {
  sched_param p{};
  p.sched_priority = *static_cast<int*>(arg);
  *static_cast<int*>(arg) = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0 ? 1 : 0;
  return nullptr;
}

}  // namespace

std::string withReceiveBuffer(const std::string& url, int bytes) {
  if (url.rfind("udpm://", 0) != 0 || url.find("recv_buf_size=") != std::string::npos) return url;
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=" + std::to_string(bytes);
}

bool realtimePriorityAllowed(int priority) {
  if (priority < sched_get_priority_min(SCHED_FIFO) || priority > sched_get_priority_max(SCHED_FIFO)) return false;
  int value = priority;
  pthread_t t;
  if (pthread_create(&t, nullptr, probe, &value) != 0) return false;
  pthread_join(t, nullptr);
  return value == 1;
}

std::string defaultChrt() { return LCDR_CHRT; }

RecorderCommand recorderCommand(const std::string& logger, const std::string& lcm_url, const std::string& log_path,
                                const std::string& chrt) {
  RecorderCommand c;
  if (!chrt.empty() && realtimePriorityAllowed(kRecorderPriority)) {
    c.argv = {chrt, "-f", std::to_string(kRecorderPriority)};
    c.realtime = true;
    c.note = "recorder under SCHED_FIFO priority " + std::to_string(kRecorderPriority);
  } else {
    c.note = chrt.empty() ? "recorder at normal priority (no chrt)"
                          : "recorder at normal priority (real-time priority not allowed here): a fast run "
                            "may lose messages, which the report counts";
  }
  for (const std::string& a :
       {logger, "--lcm-url=" + withReceiveBuffer(lcm_url), std::string("--force"), std::string("--quiet"),
        std::string("--flush-interval=100"), log_path})
    c.argv.push_back(a);
  return c;
}

}  // namespace lcdr::launch
