// Real-time settings of one process (the manifest's `realtime:` key, deploy/README.md):
// scheduling policy and priority, CPU affinity, memory locking.
//
// How they reach the process:
//   - affinity: the supervisor sets it in the child between fork and exec (exec keeps it);
//   - policy and priority: tried there too (the permission; a refusal is reported), then the
//     child goes back to normal priority: the program raises itself once loaded and locked
//     (lcmio/realtime.h; it inherits the permission), so that a restarting process never
//     starves the running loop on its CPU; policy `other` is applied in the child;
//   - memory locking needs the program's own mlockall (it cannot be done from outside), so
//     the child gets LCDR_LOCK_MEMORY=1 in its environment, which lcdr::lcmio honours
//     (lcmio/realtime.h);
//   - the whole request goes along as LCDR_REALTIME (realtimeEnvironment), so that the
//     process can compare it with what the kernel gave it and report the difference in
//     HEARTBEAT's rt_warning.
// Without the permission (no CAP_SYS_NICE, RLIMIT_RTPRIO 0) the child runs on under
// SCHED_OTHER, and the launcher says so once per process: the documented fallback.
#pragma once

#include <string>
#include <vector>

namespace lcdr::launch {

enum class SchedPolicy { kInherit, kOther, kFifo, kRr };

/// One process's real-time request. `policy == kInherit` (no `realtime:` key, or no
/// `policy:` in it): the scheduling of the launcher is kept.
struct RealtimeRequest {
  SchedPolicy policy = SchedPolicy::kInherit;
  int priority = 0;              ///< 1..99 for fifo/rr, 0 for other
  std::vector<int> cpus;         ///< empty: not pinned (the launcher's affinity)
  bool lock_memory = false;
  /// `policy:` as written when it uses ${VARIABLES} (e.g. "${LOOP_POLICY}"): the policy is
  /// decided when the deployment is resolved (resolveRealtimePolicy); "" otherwise.
  std::string policy_text;

  bool empty() const { return policy == SchedPolicy::kInherit && cpus.empty() && !lock_memory; }
  bool realtimePolicy() const { return policy == SchedPolicy::kFifo || policy == SchedPolicy::kRr; }
};

/// Sets `request.policy` from `expanded`, the value of its policy_text after variable
/// expansion: fifo, rr or other (the priority then no longer applies). Throws ManifestError
/// naming `where` ("deploy/sim.yaml: processes[0] (sim)"), the text and the value.
void resolveRealtimePolicy(RealtimeRequest& request, const std::string& expanded, const std::string& where);

/// "fifo", "rr", "other" (as in the manifest), "inherit".
const char* policyName(SchedPolicy policy);
/// "SCHED_FIFO 20", "SCHED_OTHER".
std::string describePolicy(SchedPolicy policy, int priority);
/// "SCHED_FIFO 20, cpus 0,1, memory locked" (what --dry-run and messages print).
std::string describeRealtime(const RealtimeRequest& request);

/// The environment that carries the request to the child: LCDR_REALTIME=... (always, when
/// the request is not empty) and LCDR_LOCK_MEMORY=1 (lock_memory only).
std::vector<std::string> realtimeEnvironment(const RealtimeRequest& request);

/// True for an "LCDR_REALTIME=..." or "LCDR_LOCK_MEMORY=..." entry.
bool isRealtimeEnvironment(const std::string& entry);

/// The CPUs this host has online (sysconf), for the manifest check of `cpus:`.
int onlineCpuCount();

/// Throws ManifestError (`where`: "deploy/sim.yaml: processes[2] (controller)") when a CPU
/// of `request` is not present on this host (0..onlineCpuCount()-1).
void checkCpusPresent(const RealtimeRequest& request, const std::string& where, int online_cpus);

/// The lowest real-time priority asked for by any of `requests` (fifo/rr), 0 if none.
int lowestRealtimePriority(const std::vector<RealtimeRequest>& requests);

}  // namespace lcdr::launch
