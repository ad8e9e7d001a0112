#include "lcdr/launch/realtime.h"

#include <unistd.h>

#include <algorithm>
#include <set>

#include "lcdr/launch/manifest.h"
#include "realtime_yaml.h"

namespace lcdr::launch {
namespace {

constexpr int kMaxCpu = 1023;   // CPU_SETSIZE - 1

const std::set<std::string> kRealtimeKeys = {"policy", "priority", "cpus", "lock_memory"};

std::string shownNode(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing (null)";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  return "a map";
}

[[noreturn]] void failAt(const std::string& source, const YAML::Node& node, const std::string& key,
                         const std::string& what) {
  std::string where = source;
  if (node.IsDefined() && node.Mark().line >= 0) where += ":" + std::to_string(node.Mark().line + 1);
  throw ManifestError(where + ": " + key + " " + what);
}

// A whole number in [lo, hi] written as a YAML scalar, or nothing.
bool wholeNumber(const YAML::Node& node, int lo, int hi, int* out) {
  if (!node.IsScalar()) return false;
  const std::string text = node.Scalar();
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  if (text.empty() || used != text.size() || v < lo || v > hi) return false;
  *out = static_cast<int>(v);
  return true;
}

}  // namespace

const char* policyName(SchedPolicy policy) {
  switch (policy) {
    case SchedPolicy::kOther:
      return "other";
    case SchedPolicy::kFifo:
      return "fifo";
    case SchedPolicy::kRr:
      return "rr";
    default:
      return "inherit";
  }
}

std::string describePolicy(SchedPolicy policy, int priority) {
  switch (policy) {
    case SchedPolicy::kOther:
      return "SCHED_OTHER";
    case SchedPolicy::kFifo:
      return "SCHED_FIFO " + std::to_string(priority);
    case SchedPolicy::kRr:
      return "SCHED_RR " + std::to_string(priority);
    default:
      return "the launcher's scheduling";
  }
}

std::string describeRealtime(const RealtimeRequest& r) {
  std::string out;
  if (r.policy != SchedPolicy::kInherit) out = describePolicy(r.policy, r.priority);
  if (!r.cpus.empty()) {
    out += std::string(out.empty() ? "" : ", ") + "cpus ";
    for (std::size_t i = 0; i < r.cpus.size(); ++i) out += (i ? "," : "") + std::to_string(r.cpus[i]);
  }
  if (r.lock_memory) out += std::string(out.empty() ? "" : ", ") + "memory locked";
  return out;
}

std::vector<std::string> realtimeEnvironment(const RealtimeRequest& r) {
  std::vector<std::string> env;
  if (r.empty()) return env;
  // The format lcdr::lcmio::parseRealtimeRequest reads: space-separated key=value.
  std::string v = "policy=" + std::string(policyName(r.policy));
  if (r.realtimePolicy()) v += " priority=" + std::to_string(r.priority);
  if (!r.cpus.empty()) {
    v += " cpus=";
    for (std::size_t i = 0; i < r.cpus.size(); ++i) v += (i ? "," : "") + std::to_string(r.cpus[i]);
  }
  v += std::string(" lock_memory=") + (r.lock_memory ? "1" : "0");
  env.push_back("LCDR_REALTIME=" + v);
  if (r.lock_memory) env.push_back("LCDR_LOCK_MEMORY=1");
  return env;
}

void resolveRealtimePolicy(RealtimeRequest& r, const std::string& expanded, const std::string& where) {
  if (expanded == "fifo") r.policy = SchedPolicy::kFifo;
  else if (expanded == "rr") r.policy = SchedPolicy::kRr;
  else if (expanded == "other") r.policy = SchedPolicy::kOther;
  else
    throw ManifestError(where + ".realtime.policy: '" + r.policy_text + "' expands to '" + expanded +
                        "'; it must be one of: fifo, rr, other");
  if (!r.realtimePolicy()) r.priority = 0;
  r.policy_text.clear();
}

bool isRealtimeEnvironment(const std::string& entry) {
  return entry.rfind("LCDR_REALTIME=", 0) == 0 || entry.rfind("LCDR_LOCK_MEMORY=", 0) == 0;
}

int onlineCpuCount() {
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

void checkCpusPresent(const RealtimeRequest& request, const std::string& where, int online_cpus) {
  for (const int cpu : request.cpus) {
    if (cpu >= online_cpus)
      throw ManifestError(where + ".realtime.cpus: CPU " + std::to_string(cpu) + " is not present on this host (it has " +
                          std::to_string(online_cpus) + " online: 0.." + std::to_string(online_cpus - 1) + ")");
  }
}

int lowestRealtimePriority(const std::vector<RealtimeRequest>& requests) {
  int lowest = 0;
  for (const auto& r : requests)
    if (r.realtimePolicy() && (lowest == 0 || r.priority < lowest)) lowest = r.priority;
  return lowest;
}

RealtimeRequest parseRealtimeNode(const YAML::Node& node, const std::string& key, const std::string& source) {
  if (!node.IsMap())
    failAt(source, node, key,
           "must be a map, e.g. {policy: fifo, priority: 20, cpus: [1], lock_memory: true}, got " + shownNode(node));
  std::set<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) failAt(source, kv.first, key, "has a key that is not a string: " + shownNode(kv.first));
    const std::string k = kv.first.Scalar();
    if (kRealtimeKeys.count(k) == 0)
      failAt(source, kv.first, key + "." + k, "is not a known key; valid keys of realtime: cpus, lock_memory, policy, priority");
    if (!seen.insert(k).second) failAt(source, kv.first, key + "." + k, "appears twice");
  }
  RealtimeRequest r;
  if (const YAML::Node p = node["policy"]) {
    const std::string v = p.IsScalar() ? p.Scalar() : "";
    if (v.find("${") != std::string::npos) {
      // Decided by a variable when the deployment is resolved (resolveRealtimePolicy); the
      // priority is checked now as for fifo and applies if the policy becomes fifo or rr.
      r.policy_text = v;
      r.policy = SchedPolicy::kFifo;
    } else if (v == "fifo") r.policy = SchedPolicy::kFifo;
    else if (v == "rr") r.policy = SchedPolicy::kRr;
    else if (v == "other") r.policy = SchedPolicy::kOther;
    else failAt(source, p, key + ".policy", "must be one of: fifo, rr, other, got " + shownNode(p));
  }
  if (const YAML::Node p = node["priority"]) {
    if (!r.realtimePolicy())
      failAt(source, p, key + ".priority",
             "applies to policy fifo or rr only (policy is " + std::string(policyName(r.policy)) + ")");
    if (!wholeNumber(p, 1, 99, &r.priority))
      failAt(source, p, key + ".priority", "must be a whole number in 1..99, got " + shownNode(p));
  } else if (r.realtimePolicy()) {
    failAt(source, node, key + ".priority", "is missing: policy " +
                                                (r.policy_text.empty() ? std::string(policyName(r.policy))
                                                                       : "'" + r.policy_text + "'") +
                                                " needs a priority in 1..99");
  }
  if (const YAML::Node c = node["cpus"]) {
    if (!c.IsSequence() || c.size() == 0)
      failAt(source, c, key + ".cpus", "must be a non-empty list of CPU numbers, e.g. [0, 1], got " + shownNode(c));
    for (std::size_t i = 0; i < c.size(); ++i) {
      int cpu = 0;
      const std::string k = key + ".cpus[" + std::to_string(i) + "]";
      if (!wholeNumber(c[i], 0, kMaxCpu, &cpu))
        failAt(source, c[i], k, "must be a CPU number in 0.." + std::to_string(kMaxCpu) + ", got " + shownNode(c[i]));
      if (std::find(r.cpus.begin(), r.cpus.end(), cpu) != r.cpus.end())
        failAt(source, c[i], k, "CPU " + std::to_string(cpu) + " is listed twice");
      r.cpus.push_back(cpu);
    }
  }
  if (const YAML::Node l = node["lock_memory"]) {
    const std::string v = l.IsScalar() ? l.Scalar() : "";
    if (v == "true" || v == "True" || v == "TRUE") r.lock_memory = true;
    else if (v == "false" || v == "False" || v == "FALSE") r.lock_memory = false;
    else failAt(source, l, key + ".lock_memory", "must be true or false, got " + shownNode(l));
  }
  return r;
}

}  // namespace lcdr::launch
