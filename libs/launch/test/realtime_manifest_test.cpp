// The manifest's `realtime:` key: parsing, every error naming the key and the value, the
// CPU check against this host, the environment that carries the request to the child, the
// dry-run line, and the recorder's priority below the chain. No processes are started here.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/launch/manifest.h"
#include "lcdr/launch/realtime.h"
#include "lcdr/launch/recorder.h"

namespace lcdr::launch {
namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string withRealtime(const std::string& realtime) {
  return "lcm_url: \"udpm://239.255.76.67:7667?ttl=0\"\nprocesses:\n  - name: ctl\n    command: [/bin/true]\n"
         "    realtime: " +
         realtime + "\n";
}

void expectError(const std::string& realtime, const std::string& expected) {
  try {
    parseManifest(withRealtime(realtime), "rt.yaml");
    ADD_FAILURE() << "no error for realtime: " << realtime << "\nexpected: " << expected;
  } catch (const ManifestError& e) {
    EXPECT_TRUE(contains(e.what(), expected)) << "message: " << e.what() << "\nexpected to contain: " << expected;
    EXPECT_EQ(std::string(e.what()).rfind("rt.yaml:", 0), 0u) << "the file and line come first: " << e.what();
  }
}

TEST(RealtimeManifest, ParsesPolicyPriorityCpusAndLock) {
  const Manifest m = parseManifest(withRealtime("{policy: fifo, priority: 20, cpus: [1, 0], lock_memory: true}"), "rt.yaml");
  const RealtimeRequest& r = m.processes.at(0).realtime;
  EXPECT_EQ(r.policy, SchedPolicy::kFifo);
  EXPECT_EQ(r.priority, 20);
  EXPECT_EQ(r.cpus, (std::vector<int>{1, 0}));
  EXPECT_TRUE(r.lock_memory);
  EXPECT_EQ(describeRealtime(r), "SCHED_FIFO 20, cpus 1,0, memory locked");

  const RealtimeRequest rr = parseManifest(withRealtime("{policy: rr, priority: 99}"), "rt.yaml").processes[0].realtime;
  EXPECT_EQ(rr.policy, SchedPolicy::kRr);
  EXPECT_EQ(rr.priority, 99);
  const RealtimeRequest other = parseManifest(withRealtime("{policy: other}"), "rt.yaml").processes[0].realtime;
  EXPECT_EQ(other.policy, SchedPolicy::kOther);
  EXPECT_FALSE(other.empty());
  const RealtimeRequest lock = parseManifest(withRealtime("{lock_memory: true}"), "rt.yaml").processes[0].realtime;
  EXPECT_EQ(lock.policy, SchedPolicy::kInherit);   // no policy: the launcher's scheduling
  EXPECT_TRUE(lock.lock_memory);
  // No realtime key: nothing asked for, nothing passed on.
  const Manifest none = parseManifest(
      "lcm_url: \"udpm://239.255.76.67:7667?ttl=0\"\nprocesses:\n  - name: a\n    command: [/bin/true]\n", "n.yaml");
  EXPECT_TRUE(none.processes[0].realtime.empty());
  EXPECT_TRUE(realtimeEnvironment(none.processes[0].realtime).empty());
}

TEST(RealtimeManifest, RefusesBadValuesNamingKeyAndValue) {
  expectError("{policy: deadline, priority: 5}", "processes[0] (ctl).realtime.policy must be one of: fifo, rr, other, got 'deadline'");
  expectError("{policy: fifo, priority: 0}", "processes[0] (ctl).realtime.priority must be a whole number in 1..99, got '0'");
  expectError("{policy: fifo, priority: 100}", "realtime.priority must be a whole number in 1..99, got '100'");
  expectError("{policy: rr, priority: 2.5}", "realtime.priority must be a whole number in 1..99, got '2.5'");
  expectError("{policy: fifo}", "realtime.priority is missing: policy fifo needs a priority in 1..99");
  expectError("{policy: other, priority: 10}", "realtime.priority applies to policy fifo or rr only (policy is other)");
  expectError("{priority: 10}", "realtime.priority applies to policy fifo or rr only (policy is inherit)");
  expectError("{cpus: []}", "realtime.cpus must be a non-empty list of CPU numbers, e.g. [0, 1], got a list");
  expectError("{cpus: 1}", "realtime.cpus must be a non-empty list of CPU numbers, e.g. [0, 1], got '1'");
  expectError("{cpus: [0, -1]}", "realtime.cpus[1] must be a CPU number in 0..1023, got '-1'");
  expectError("{cpus: [0, 0]}", "realtime.cpus[1] CPU 0 is listed twice");
  expectError("{lock_memory: yes please}", "realtime.lock_memory must be true or false, got 'yes please'");
  expectError("{nice: 5}", "realtime.nice is not a known key; valid keys of realtime: cpus, lock_memory, policy, priority");
  expectError("fifo", "processes[0] (ctl).realtime must be a map, e.g. {policy: fifo, priority: 20, cpus: [1], lock_memory: true}, got 'fifo'");
  expectError("{policy: fifo, priority: 5, policy: rr}", "appears twice");
}

TEST(RealtimeManifest, CpuNotPresentOnThisHostIsRefusedWhenResolving) {
  const int online = onlineCpuCount();
  ASSERT_GE(online, 1);
  const Manifest m = parseManifest(withRealtime("{cpus: [" + std::to_string(online) + "]}"), "rt.yaml");
  LaunchSettings settings;
  settings.config_path = "/c.yaml";
  settings.bin_dir = "/bin";
  try {
    resolveDeployment(m, settings);
    ADD_FAILURE() << "CPU " << online << " accepted on a host with " << online << " CPUs";
  } catch (const ManifestError& e) {
    EXPECT_TRUE(contains(e.what(), "rt.yaml: processes[0] (ctl).realtime.cpus: CPU " + std::to_string(online) +
                                       " is not present on this host (it has " + std::to_string(online) + " online"))
        << e.what();
  }
  // The last CPU is fine.
  const Manifest ok = parseManifest(withRealtime("{cpus: [" + std::to_string(online - 1) + "]}"), "rt.yaml");
  EXPECT_EQ(resolveDeployment(ok, settings).processes.at(0).realtime.cpus, std::vector<int>{online - 1});
}

TEST(RealtimeManifest, ResolvedProcessCarriesTheRequestAndTheDryRunShowsIt) {
  LaunchSettings settings;
  settings.config_path = "/c.yaml";
  settings.bin_dir = "/bin";
  const Deployment d =
      resolveDeployment(parseManifest(withRealtime("{policy: fifo, priority: 15, cpus: [0], lock_memory: true}"), "rt.yaml"),
                        settings);
  const ProcessSpec& p = d.processes.at(0);
  EXPECT_EQ(p.realtime.policy, SchedPolicy::kFifo);
  EXPECT_EQ(p.realtime.priority, 15);
  const auto has = [&](const std::string& entry) {
    for (const auto& e : p.env)
      if (e == entry) return true;
    return false;
  };
  EXPECT_TRUE(has("LCDR_REALTIME=policy=fifo priority=15 cpus=0 lock_memory=1"));
  EXPECT_TRUE(has("LCDR_LOCK_MEMORY=1"));
  const std::string dry = describeDeployment(d);
  EXPECT_TRUE(contains(dry, "ctl (required): /bin/true\n    realtime: SCHED_FIFO 15, cpus 0, memory locked\n")) << dry;
}

TEST(RealtimeManifest, PolicyFromAVariableIsDecidedWhenResolving) {
  const Manifest m = parseManifest(
      "lcm_url: \"udpm://239.255.76.67:7667?ttl=0\"\ndefaults:\n  LOOP_POLICY: other\nprocesses:\n"
      "  - name: ctl\n    command: [/bin/true]\n    realtime: {policy: \"${LOOP_POLICY}\", priority: 18}\n",
      "rt.yaml");
  LaunchSettings settings;
  settings.config_path = "/c.yaml";
  settings.bin_dir = "/bin";
  RealtimeRequest r = resolveDeployment(m, settings).processes.at(0).realtime;
  EXPECT_EQ(r.policy, SchedPolicy::kOther);   // the default
  EXPECT_EQ(r.priority, 0);
  settings.sets = {{"LOOP_POLICY", "fifo"}};
  r = resolveDeployment(m, settings).processes.at(0).realtime;
  EXPECT_EQ(r.policy, SchedPolicy::kFifo);
  EXPECT_EQ(r.priority, 18);
  settings.sets = {{"LOOP_POLICY", "sometimes"}};
  try {
    resolveDeployment(m, settings);
    ADD_FAILURE() << "policy 'sometimes' accepted";
  } catch (const ManifestError& e) {
    EXPECT_TRUE(contains(e.what(), "rt.yaml: processes[0] (ctl).realtime.policy: '${LOOP_POLICY}' expands to "
                                   "'sometimes'; it must be one of: fifo, rr, other"))
        << e.what();
  }
  expectError("{policy: \"${P}\"}", "realtime.priority is missing: policy '${P}' needs a priority in 1..99");
}

TEST(RealtimeManifest, RecorderStaysBelowTheChain) {
  EXPECT_EQ(lowestRealtimePriority({}), 0);
  RealtimeRequest a, b, c;
  a.policy = SchedPolicy::kFifo;
  a.priority = 20;
  b.policy = SchedPolicy::kRr;
  b.priority = 12;
  c.policy = SchedPolicy::kOther;
  EXPECT_EQ(lowestRealtimePriority({a, b, c}), 12);
  EXPECT_EQ(recorderPriority(12), 1);
  EXPECT_LT(recorderPriority(2), 2);
  EXPECT_EQ(recorderPriority(1), 0);   // nothing below FIFO 1: normal priority
  EXPECT_EQ(recorderPriority(0), 0);   // a chain at normal priority: the recorder too
  const RecorderCommand normal = recorderCommand("/usr/bin/lcm-logger", "udpm://239.255.76.67:7667?ttl=0", "x.lcmlog",
                                                 "/usr/bin/chrt", 0);
  EXPECT_FALSE(normal.realtime);
  EXPECT_EQ(normal.argv.at(0), "/usr/bin/lcm-logger");
  EXPECT_TRUE(contains(normal.note, "normal priority")) << normal.note;
}

}  // namespace
}  // namespace lcdr::launch
