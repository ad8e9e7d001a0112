// The process side of the real-time settings (deploy/README.md, "Real-time settings"): every
// LCDR process locks its memory when asked to, and reports what it asked for and did not get.
//
// A launcher (lcdr-launch, libs/launch/realtime.h) or a systemd unit (deploy/systemd) sets the
// affinity and grants the priority (RLIMIT_RTPRIO) from outside, and passes the request in the
// environment; the process raises itself (all its threads) to a real-time policy after locking
// its memory, so that its loading never runs at the loop's priority:
//   LCDR_REALTIME="policy=fifo priority=20 cpus=1 lock_memory=1"   (what was asked for)
//   LCDR_LOCK_MEMORY=1                                              (mlockall here)
// Memory locking has to be done by the process itself: mlockall(MCL_CURRENT | MCL_FUTURE), so
// that no page of the loop is ever faulted in from disk or swap. Without CAP_IPC_LOCK and with a
// finite RLIMIT_MEMLOCK, MCL_FUTURE would make any later allocation past the limit fail, so only
// MCL_CURRENT is tried then. Whatever differs from the request is the process's rt_warning
// (HEARTBEAT), printed once to stderr; the process runs on with what it got.
#pragma once

#include <cstdint>
#include <string>

namespace lcdr::lcmio {

/// LCDR_REALTIME, parsed. policy: -1 = not asked (inherit), else SCHED_OTHER/FIFO/RR.
struct RealtimeRequestEnv {
  int policy = -1;
  int priority = 0;
  std::int64_t cpu_mask = 0;     ///< 0: not pinned
  bool lock_memory = false;
};

/// Parses the LCDR_REALTIME format. Throws std::invalid_argument naming the bad word.
RealtimeRequestEnv parseRealtimeRequest(const std::string& text);

/// mlockall as described above. Returns "" on success, else what went wrong.
std::string lockMemory();

/// Raises every thread of this process to the fifo/rr policy LCDR_REALTIME asks for (the
/// launcher and the units start it at normal priority); a refusal shows in the comparison of
/// applyRealtimeEnvironment().
void raiseToRequest();

/// Reads LCDR_REALTIME and LCDR_LOCK_MEMORY, locks memory if asked, and compares the request
/// with the kernel's (currentScheduling). Returns the warning ("" if all was obtained).
std::string applyRealtimeEnvironment();
/// The same, calling `before_compare` (e.g. raiseToRequest) after the lock.
std::string applyRealtimeEnvironment(void (*before_compare)());

/// raiseToRequest() and applyRealtimeEnvironment() once per process (the first call does it and prints a
/// non-empty warning to stderr as "<name>: real-time: ..."); later calls return the same.
/// lcmio::Node's constructor calls it, so every LCDR process honours the request.
const std::string& realtimeStartup(const std::string& name);

}  // namespace lcdr::lcmio
