// The recorder: lcdr-record (record.h; lcm-logger's log format and options), set up so that
// it records every message without ever delaying the loop.
//
// Why it needs help: LCM 1.3.1 keeps at most 30 undelivered messages per subscription
// (lcm_subscription_set_queue_capacity's default, which lcm-logger does not change) and
// drops the rest in its receive thread. A lockstep run publishes ~20,000 messages per
// second, so a logger that is not scheduled for 1.5 ms loses messages. The remedies:
//   - lcdr-record takes messages off a large queue into memory and writes the log from
//     another thread (record.h);
//   - it runs under SCHED_FIFO 1 (chrt) where the system allows it, so that no normal
//     process (a compiler, the planner) starves it;
//   - its socket asks for an 8 MiB receive buffer (the URL option recv_buf_size; the
//     kernel caps it at net.core.rmem_max, which scripts/setup raises).
// The analysis (runlog) counts what is lost anyway, from the publishers' seq numbers.
//
// The recorder must never outrank the loop: a logger above the chain delays the chain
// whenever it handles a message. So SCHED_FIFO 1 is the lowest real-time priority (below
// every process of a chain at FIFO 2 or more), and the recorder runs at normal priority when
// the chain itself is not real-time (recorderPriority). Measured: deploy/README.md, "The
// recorder".
#pragma once

#include <string>
#include <vector>

namespace lcdr::launch {

/// The receive buffer the recorder (and lcdr-launch's own listener) asks for
/// (lcmio::withReceiveBuffer) [bytes].
inline constexpr int kRecorderReceiveBufferBytes = 8 << 20;

/// True if this process may start a child under SCHED_FIFO priority `priority` (probed on
/// a short-lived thread: root without CAP_SYS_NICE, e.g. in a container, may not).
bool realtimePriorityAllowed(int priority);

struct RecorderCommand {
  std::vector<std::string> argv;
  bool realtime = false;    ///< started under chrt -f
  std::string note;         ///< what was chosen and why, for the user
};

/// The recorder's SCHED_FIFO priority for a chain whose lowest real-time priority is
/// `chain_priority` (0: no process of the chain asks for one): 1 when chain_priority >= 2,
/// else 0 (normal priority: it may not outrank the chain).
int recorderPriority(int chain_priority);

/// The command that records every channel of `lcm_url` into `log_path` with `logger`
/// (lcdr-record, or lcm-logger: the same options; --lcm-url=, as lcm-logger's short -l is
/// broken in 1.3.1), under SCHED_FIFO `priority`
/// where allowed (0: normal priority). `chrt` empty: never real-time.
RecorderCommand recorderCommand(const std::string& logger, const std::string& lcm_url, const std::string& log_path,
                                const std::string& chrt, int priority);
/// The same for a chain at real-time priorities of 2 or more (the deployments of deploy/):
/// priority recorderPriority(2) = 1.
RecorderCommand recorderCommand(const std::string& logger, const std::string& lcm_url, const std::string& log_path,
                                const std::string& chrt);

/// The supervisor must hear every HEARTBEAT of a deployment whose loop runs under SCHED_FIFO:
/// on udpm:// its socket also gets every loop datagram (~25,000 per second in lockstep), and a
/// supervisor at normal priority on a loaded host falls behind, its socket buffer overflows and
/// it takes a running process for hung (measured: "'sim' stopped heart-beating (none for
/// 1.02 s)" in lcdr-run lockstep runs at a load average of 20). So, when `chain_priority` >= 2
/// (recorderPriority), this process moves itself to SCHED_FIFO 2 (above the recorder, below the
/// loop) with SCHED_RESET_ON_FORK (the
/// children it starts still begin at normal priority, as they would have inherited), but only
/// if it runs at normal priority now (under chrt its children inherit its policy). Returns what
/// was done, for the user ("" if nothing).
std::string raiseSupervisorPriority(int chain_priority);

/// The chrt found at build time ("" if none).
std::string defaultChrt();

}  // namespace lcdr::launch
