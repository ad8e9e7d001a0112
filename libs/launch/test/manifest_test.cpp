// Manifest parsing and validation (every error names the key and the value), variable
// expansion, override order (defaults < environment < --set < LCDR_CONFIG/LCDR_BIN;
// manifest lcm_url < $LCM_DEFAULT_URL < --lcm-url), program resolution and the dry-run
// description. No processes are started here.
#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/launch/manifest.h"

namespace lcdr::launch {
namespace {

const char* kMinimal = R"yaml(
lcm_url: "udpm://239.255.76.67:7667?ttl=0"
processes:
  - name: a
    command: [/bin/true]
)yaml";

// Asserts that parsing `yaml` throws a ManifestError whose message contains `expected`.
void expectError(const std::string& yaml, const std::string& expected) {
  try {
    parseManifest(yaml, "test.yaml");
    ADD_FAILURE() << "no error for:\n" << yaml << "\nexpected: " << expected;
  } catch (const ManifestError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
        << "message: " << e.what() << "\nexpected to contain: " << expected;
    EXPECT_EQ(std::string(e.what()).rfind("test.yaml", 0), 0u) << "message should start with the file: " << e.what();
  }
}

// A manifest with one process whose map body is `process_body` (YAML, 4-space indented).
std::string withProcess(const std::string& process_body) {
  return "lcm_url: \"udpm://239.255.76.67:7667?ttl=0\"\nprocesses:\n  - name: a\n" + process_body;
}

TEST(Manifest, ParsesEveryField) {
  const Manifest m = parseManifest(R"yaml(
description: two processes
lcm_url: "udpm://239.255.76.67:${PORT}?ttl=0"
stop_grace_ms: 500
defaults:
  PORT: "7667"
  MODE: lockstep
processes:
  - name: sim
    command: [lcdr-sim, --mode, "${MODE}", --duration, 0.5]
    required: true
    restart: never
    env:
      OMP_NUM_THREADS: "1"
      TAG: "${MODE}"
  - name: logger.1
    command: [lcm-logger]
    required: false
)yaml",
                                   "m.yaml");
  EXPECT_EQ(m.source, "m.yaml");
  EXPECT_EQ(m.description, "two processes");
  EXPECT_EQ(m.lcm_url, "udpm://239.255.76.67:${PORT}?ttl=0");   // expanded later
  EXPECT_EQ(m.stop_grace.count(), 500);
  EXPECT_EQ(m.defaults.at("PORT"), "7667");
  EXPECT_EQ(m.defaults.at("MODE"), "lockstep");
  ASSERT_EQ(m.processes.size(), 2u);
  EXPECT_EQ(m.processes[0].name, "sim");
  EXPECT_EQ(m.processes[0].command, (std::vector<std::string>{"lcdr-sim", "--mode", "${MODE}", "--duration", "0.5"}));
  EXPECT_TRUE(m.processes[0].required);
  EXPECT_EQ(m.processes[0].restart, RestartPolicy::kNever);
  ASSERT_EQ(m.processes[0].env.size(), 2u);
  EXPECT_EQ(m.processes[0].env[0], (std::pair<std::string, std::string>{"OMP_NUM_THREADS", "1"}));
  EXPECT_EQ(m.processes[0].env[1], (std::pair<std::string, std::string>{"TAG", "${MODE}"}));
  EXPECT_EQ(m.processes[1].name, "logger.1");
  EXPECT_FALSE(m.processes[1].required);
}

TEST(Manifest, DefaultsOfOptionalFields) {
  const Manifest m = parseManifest(kMinimal);
  EXPECT_EQ(m.source, "<manifest>");
  EXPECT_TRUE(m.description.empty());
  EXPECT_TRUE(m.defaults.empty());
  EXPECT_EQ(m.stop_grace.count(), 3000);
  ASSERT_EQ(m.processes.size(), 1u);
  EXPECT_TRUE(m.processes[0].required);   // a process is required unless it says otherwise
  EXPECT_EQ(m.processes[0].restart, RestartPolicy::kNever);
  EXPECT_TRUE(m.processes[0].env.empty());
}

TEST(Manifest, DocumentErrors) {
  expectError("", "the manifest is empty");
  expectError("- a\n- b\n", "the manifest must be a map with lcm_url and processes, got a list");
  expectError("lcm_url: [\n", "invalid YAML");
  expectError(std::string(kMinimal) + "foo: 1\n",
              "foo is not a known key; valid keys: defaults, deployment, description, host, lcm_url, processes, "
              "stop_grace_ms");
  expectError(std::string(kMinimal) + "lcm_url: again\n", "lcm_url appears twice");
}

TEST(Manifest, ErrorsCarryTheLineNumber) {
  expectError(withProcess("    command: [/bin/true]\n    restart: always\n"), "test.yaml:5: processes[0] (a).restart");
}

TEST(Manifest, LcmUrlErrors) {
  expectError("processes:\n  - {name: a, command: [x]}\n", "lcm_url is missing");
  expectError("lcm_url: \"\"\nprocesses:\n  - {name: a, command: [x]}\n", "lcm_url must not be empty");
  expectError("lcm_url: [a]\nprocesses:\n  - {name: a, command: [x]}\n", "lcm_url must be a string, got a list");
  expectError("lcm_url: u://x\ndescription: {a: 1}\nprocesses:\n  - {name: a, command: [x]}\n",
              "description must be a string, got a map");
}

TEST(Manifest, ProcessListErrors) {
  expectError("lcm_url: u://x\n", "processes is missing");
  expectError("lcm_url: u://x\nprocesses: {a: 1}\n", "processes must be a list of processes, got a map");
  expectError("lcm_url: u://x\nprocesses: []\n", "processes must list at least one process");
  expectError("lcm_url: u://x\nprocesses: [x]\n", "processes[0] must be a map with name and command, got 'x'");
}

TEST(Manifest, ProcessErrors) {
  expectError("lcm_url: u://x\nprocesses:\n  - command: [x]\n", "processes[0].name is missing");
  expectError("lcm_url: u://x\nprocesses:\n  - {name: 'a b', command: [x]}\n",
              "processes[0].name must be letters, digits, '_', '-' or '.' (starting with a letter or digit), got 'a b'");
  expectError("lcm_url: u://x\nprocesses:\n  - {name: [a], command: [x]}\n", "processes[0].name must be a string, got a list");
  expectError("lcm_url: u://x\nprocesses:\n  - {name: a, command: [x]}\n  - {name: a, command: [y]}\n",
              "processes[1].name 'a' is a duplicate: processes[0] has the same name");
  expectError(withProcess("    comand: [x]\n"),
              "processes[0] (a).comand is not a known key; valid keys of a process: command, env, heartbeat, heartbeat_timeout_s, name, realtime, required, restart, restart_backoff_s, restart_limit, startup_timeout_s");
  expectError(withProcess("    required: false\n"), "processes[0] (a).command is missing");
  expectError(withProcess("    command: lcdr-sim --mode lockstep\n"),
              "processes[0] (a).command must be a list of strings, e.g. [lcdr-sim, --config, \"${LCDR_CONFIG}\"], "
              "got 'lcdr-sim --mode lockstep'");
  expectError(withProcess("    command: []\n"), "processes[0] (a).command is empty; it needs at least the program");
  expectError(withProcess("    command: [x, [y]]\n"), "processes[0] (a).command[1] must be a string, got a list");
  expectError(withProcess("    command: [\"\", y]\n"), "processes[0] (a).command[0] (the program) is empty");
  expectError(withProcess("    command: [x]\n    required: maybe\n"),
              "processes[0] (a).required must be true or false, got 'maybe'");
  expectError(withProcess("    command: [x]\n    required:\n"),
              "processes[0] (a).required must be true or false, got nothing (null)");
  expectError(withProcess("    command: [x]\n    restart: always\n"),
              "processes[0] (a).restart must be one of: never, on-failure, got 'always'");
  expectError(withProcess("    command: [x]\n    restart_limit: 2\n"),
              "processes[0] (a).restart must be on-failure for restart_limit or restart_backoff_s to apply");
  expectError(withProcess("    command: [x]\n    restart: on-failure\n    restart_limit: 1.5\n"),
              "processes[0] (a).restart_limit must be a whole number, got '1.5'");
  expectError(withProcess("    command: [x]\n    restart: on-failure\n    restart_backoff_s: -1\n"),
              "processes[0] (a).restart_backoff_s must be a number in 0.01..60, got '-1'");
  expectError(withProcess("    command: [x]\n    heartbeat_timeout_s: nan\n"),
              "processes[0] (a).heartbeat_timeout_s must be a number in 0.2..60, got 'nan'");
  expectError(withProcess("    command: [x]\n    heartbeat: maybe\n"),
              "processes[0] (a).heartbeat must be true or false, got 'maybe'");
  expectError(withProcess("    command: [x]\n    env: [A=1]\n"), "processes[0] (a).env must be a map NAME: value, got a list");
  expectError(withProcess("    command: [x]\n    env: {1A: x}\n"), "processes[0] (a).env.1A is not a variable name");
  expectError(withProcess("    command: [x]\n    env: {LCM_DEFAULT_URL: x}\n"),
              "processes[0] (a).env.LCM_DEFAULT_URL is set by the launcher for every process; use lcm_url or --lcm-url");
  expectError(withProcess("    command: [x]\n    env: {A: [1]}\n"), "processes[0] (a).env.A must be a string, got a list");
}

TEST(Manifest, DefaultsAndGraceErrors) {
  const std::string base = std::string(kMinimal);
  expectError(base + "defaults: [A]\n", "defaults must be a map NAME: value, got a list");
  expectError(base + "defaults: {1X: a}\n", "defaults.1X is not a variable name ([A-Za-z_][A-Za-z0-9_]*)");
  expectError(base + "defaults: {LCDR_CONFIG: a}\n",
              "defaults.LCDR_CONFIG is set by the launcher (--config, --bin-dir) and cannot have a default");
  expectError(base + "defaults: {LCDR_BIN: a}\n", "defaults.LCDR_BIN is set by the launcher");
  expectError(base + "defaults:\n  FOO:\n", "defaults.FOO must be a string, got nothing (null)");
  for (const char* bad : {"abc", "0", "-5", "1.5", "600001", "[1]"})
    expectError(base + "stop_grace_ms: " + bad + "\n", "stop_grace_ms must be a whole number of milliseconds in 1..600000");
}

TEST(Manifest, LoadFileErrors) {
  try {
    loadManifest("/nonexistent/deploy.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ManifestError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read manifest /nonexistent/deploy.yaml"), std::string::npos) << e.what();
  }
}

// --- Variables --------------------------------------------------------------------------

const std::map<std::string, std::string> kVars = {{"A", "1"}, {"B", "two"}, {"EMPTY", ""}, {"REF", "${A}"}};

std::string expandError(const std::string& text) {
  try {
    expandVariables(text, kVars, "where");
  } catch (const ManifestError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Variables, Expansion) {
  EXPECT_EQ(expandVariables("plain", kVars, "w"), "plain");
  EXPECT_EQ(expandVariables("${A}", kVars, "w"), "1");
  EXPECT_EQ(expandVariables("x${A}y${B}z", kVars, "w"), "x1ytwoz");
  EXPECT_EQ(expandVariables("${A}${B}", kVars, "w"), "1two");
  EXPECT_EQ(expandVariables("[${EMPTY}]", kVars, "w"), "[]");
  EXPECT_EQ(expandVariables("${REF}", kVars, "w"), "${A}");   // values are not expanded again
  // Only ${...} is special: shell syntax passes through to `sh -c`.
  EXPECT_EQ(expandVariables("echo $$ $HOME $1 $", kVars, "w"), "echo $$ $HOME $1 $");
  EXPECT_EQ(expandVariables("$${A} $${", kVars, "w"), "${A} ${");
}

TEST(Variables, ExpansionErrors) {
  EXPECT_EQ(expandError("--x=${NOPE}"),
            "where: undefined variable ${NOPE} in '--x=${NOPE}'; define it with --set NOPE=VALUE, in the environment, "
            "or under the manifest's defaults");
  EXPECT_NE(expandError("${A").find("where: '${' without a closing '}' in '${A'"), std::string::npos);
  EXPECT_NE(expandError("${1A}").find("where: '${1A}' in '${1A}' is not a variable name"), std::string::npos);
  EXPECT_NE(expandError("${}").find("'${}' in '${}' is not a variable name"), std::string::npos);
  EXPECT_NE(expandError("${A B}").find("is not a variable name"), std::string::npos);
}

TEST(Variables, SetArguments) {
  const auto sets = parseSetArguments({"A=1", "B=", "C=x=y", "A=2"});
  EXPECT_EQ(sets.at("A"), "2");   // the later --set wins
  EXPECT_EQ(sets.at("B"), "");
  EXPECT_EQ(sets.at("C"), "x=y");
  for (const char* bad : {"NOEQUALS", "=v", "1A=v", "A B=v"}) {
    try {
      parseSetArguments({bad});
      ADD_FAILURE() << "no error for " << bad;
    } catch (const ManifestError& e) {
      EXPECT_EQ(std::string(e.what()), "--set '" + std::string(bad) +
                                           "': expected NAME=VALUE with NAME like SIM_MODE ([A-Za-z_][A-Za-z0-9_]*)");
    }
  }
}

TEST(Variables, OverrideOrder) {
  Manifest m = parseManifest(kMinimal);
  m.defaults = {{"D_ONLY", "d"}, {"D_E", "d"}, {"D_E_S", "d"}};
  LaunchSettings s;
  s.config_path = "/cfg.yaml";
  s.bin_dir = "/bin-dir";
  s.environment = {{"D_E", "e"}, {"D_E_S", "e"}, {"E_ONLY", "e"}, {"LCDR_CONFIG", "/env.yaml"}, {"LCDR_BIN", "/env"}};
  s.sets = {{"D_E_S", "s"}, {"S_ONLY", "s"}};
  const auto vars = deploymentVariables(m, s);
  EXPECT_EQ(vars.at("D_ONLY"), "d");
  EXPECT_EQ(vars.at("D_E"), "e");        // environment over defaults
  EXPECT_EQ(vars.at("D_E_S"), "s");      // --set over both
  EXPECT_EQ(vars.at("E_ONLY"), "e");
  EXPECT_EQ(vars.at("S_ONLY"), "s");
  EXPECT_EQ(vars.at("LCDR_CONFIG"), "/cfg.yaml");   // the launcher's own over the environment
  EXPECT_EQ(vars.at("LCDR_BIN"), "/bin-dir");

  for (const char* reserved : {"LCDR_CONFIG", "LCDR_BIN"}) {
    s.sets = {{reserved, "x"}};
    EXPECT_THROW(deploymentVariables(m, s), ManifestError) << reserved;
  }
}

TEST(LcmUrl, FlagOverEnvironmentOverManifest) {
  EXPECT_EQ(chooseLcmUrl("m://", "", ""), "m://");
  EXPECT_EQ(chooseLcmUrl("m://", "e://", ""), "e://");
  EXPECT_EQ(chooseLcmUrl("m://", "e://", "f://"), "f://");
  EXPECT_EQ(chooseLcmUrl("m://", "", "f://"), "f://");
}

TEST(Programs, Resolution) {
  EXPECT_EQ(resolveProgram("/bin/sh", "/b", "/usr/bin"), "/bin/sh");
  EXPECT_EQ(resolveProgram("./tool", "/b", "/usr/bin"), "./tool");
  EXPECT_EQ(resolveProgram("lcdr-sim", "/b", "/usr/bin"), "/b/lcdr-sim");
  EXPECT_EQ(resolveProgram("lcdr-sim", "/b/", "/usr/bin"), "/b/lcdr-sim");
  EXPECT_EQ(resolveProgram("sh", "/b", "/nonexistent:/bin"), "/bin/sh");
  EXPECT_EQ(resolveProgram("no-such-program-lcdr", "/b", "/bin:/usr/bin"), "no-such-program-lcdr");
}

// --- Resolution of a whole deployment ---------------------------------------------------

LaunchSettings settings() {
  LaunchSettings s;
  s.config_path = "/etc/lcdr.yaml";
  s.bin_dir = "/opt/lcdr/bin";
  s.environment = {{"PATH", "/usr/bin:/bin"}};
  return s;
}

TEST(Deployment, SimManifestWithItsDefaults) {
  const Manifest m = loadManifest(std::string(LCDR_DEPLOY_DIR) + "/sim.yaml");
  const Deployment d = resolveDeployment(m, settings());
  EXPECT_EQ(d.lcm_url, "udpm://239.255.76.67:7667?ttl=0");
  ASSERT_EQ(d.processes.size(), 6u);
  EXPECT_EQ(d.processes[0].name, "sim");
  EXPECT_EQ(d.processes[0].argv,
            (std::vector<std::string>{"/opt/lcdr/bin/lcdr-sim", "--mode", "lockstep", "--cable-model", "ideal",
                                      "--duration", "0", "--start-pos=0,0,-0.4", "--config", "/etc/lcdr.yaml",
                                      "--sim-config="}));
  const char* names[] = {"sim", "estimator", "controller", "planner"};
  for (std::size_t i = 0; i < 4; ++i) {
    const ProcessSpec& p = d.processes[i];
    EXPECT_EQ(p.name, names[i]);
    // The controller is not required: the robot side outlives it (deploy/sim.yaml).
    EXPECT_EQ(p.required, p.name != "controller") << p.name;
    EXPECT_EQ(p.argv[0], "/opt/lcdr/bin/lcdr-" + p.name);
    EXPECT_EQ(p.env.at(0), "LCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=0") << p.name;
    // The loop with its memory locked, at normal priority unless LOOP_POLICY=fifo.
    EXPECT_EQ(p.realtime.policy, SchedPolicy::kOther) << p.name;
    // The request the process reads (and acts on: it raises itself to a fifo/rr policy) is the
    // resolved one, never the manifest's before ${LOOP_POLICY} is known.
    EXPECT_NE(std::find_if(p.env.begin(), p.env.end(),
                           [](const std::string& e) { return e.rfind("LCDR_REALTIME=policy=other ", 0) == 0; }),
              p.env.end())
        << p.name;
    EXPECT_EQ(p.realtime.lock_memory, p.name != "planner") << p.name;
    if (p.name == "estimator" || p.name == "controller") {
      EXPECT_EQ(p.argv, (std::vector<std::string>{p.argv[0], "--config", "/etc/lcdr.yaml", "--cable-model", "ideal"}));
    } else if (i > 0) {
      EXPECT_EQ(p.argv, (std::vector<std::string>{p.argv[0], "--config", "/etc/lcdr.yaml"}));
    }
  }
  // The DDS bridge, not required, on the default domain.
  const ProcessSpec& bridge = d.processes[4];
  EXPECT_EQ(bridge.name, "dds-bridge");
  EXPECT_FALSE(bridge.required);
  EXPECT_EQ(bridge.argv, (std::vector<std::string>{"/opt/lcdr/bin/lcdr-dds-bridge", "--config", "/etc/lcdr.yaml",
                                                   "--domain", "0"}));
  // The viewer, not required, on a free port.
  const ProcessSpec& viewer = d.processes[5];
  EXPECT_EQ(viewer.name, "viewer");
  EXPECT_FALSE(viewer.required);
  EXPECT_EQ(viewer.argv, (std::vector<std::string>{"/opt/lcdr/bin/lcdr-viewer", "--config", "/etc/lcdr.yaml",
                                                   "--port", "0"}));
}

TEST(Deployment, SimManifestOverridden) {
  const Manifest m = loadManifest(std::string(LCDR_DEPLOY_DIR) + "/sim.yaml");
  LaunchSettings s = settings();
  s.environment["CABLE_MODEL"] = "elastic";
  s.environment["SIM_MODE"] = "lockstep";
  s.environment["LCM_DEFAULT_URL"] = "udpm://239.255.76.67:7701?ttl=0";
  s.sets = {{"SIM_MODE", "realtime"}, {"DURATION", "12.5"}, {"START_POS", "-0.1,0,-0.4"}};
  const Deployment d = resolveDeployment(m, s);
  EXPECT_EQ(d.lcm_url, "udpm://239.255.76.67:7701?ttl=0");
  EXPECT_EQ(d.processes[0].argv,
            (std::vector<std::string>{"/opt/lcdr/bin/lcdr-sim", "--mode", "realtime", "--cable-model", "elastic",
                                      "--duration", "12.5", "--start-pos=-0.1,0,-0.4", "--config", "/etc/lcdr.yaml",
                                      "--sim-config="}));
  s.lcm_url = "udpm://239.255.76.67:7702?ttl=0";
  EXPECT_EQ(resolveDeployment(m, s).processes[3].env[0], "LCM_DEFAULT_URL=udpm://239.255.76.67:7702?ttl=0");
}

TEST(Deployment, ExpandsUrlCommandAndEnv) {
  const Manifest m = parseManifest(R"yaml(
lcm_url: "udpm://239.255.76.67:${PORT}?ttl=0"
defaults: {PORT: "7667", WHO: world}
processes:
  - name: hello
    command: [sh, -c, "echo hello ${WHO}", "${LCDR_BIN}/x"]
    required: false
    env: {GREETING: "hi ${WHO}"}
)yaml",
                                   "h.yaml");
  LaunchSettings s = settings();
  s.sets = {{"PORT", "7710"}};
  const Deployment d = resolveDeployment(m, s);
  EXPECT_EQ(d.source, "h.yaml");
  EXPECT_EQ(d.lcm_url, "udpm://239.255.76.67:7710?ttl=0");
  const ProcessSpec& p = d.processes[0];
  EXPECT_FALSE(p.required);
  ASSERT_EQ(p.argv.size(), 4u);
  EXPECT_TRUE(p.argv[0] == "/usr/bin/sh" || p.argv[0] == "/bin/sh") << p.argv[0];
  EXPECT_EQ(p.argv[2], "echo hello world");
  EXPECT_EQ(p.argv[3], "/opt/lcdr/bin/x");
  EXPECT_EQ(p.env, (std::vector<std::string>{"LCM_DEFAULT_URL=udpm://239.255.76.67:7710?ttl=0", "GREETING=hi world"}));
}

std::string resolveError(const std::string& yaml, const LaunchSettings& s) {
  try {
    resolveDeployment(parseManifest(yaml, "r.yaml"), s);
  } catch (const ManifestError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Deployment, ResolutionErrorsNameTheKey) {
  const LaunchSettings s = settings();
  EXPECT_EQ(resolveError("lcm_url: u://x\nprocesses:\n  - {name: a, command: [x]}\n  - {name: b, command: [x, \"${NOPE}\"]}\n", s),
            "r.yaml: processes[1] (b).command[1]: undefined variable ${NOPE} in '${NOPE}'; define it with --set "
            "NOPE=VALUE, in the environment, or under the manifest's defaults");
  EXPECT_NE(resolveError("lcm_url: \"${NOPE}\"\nprocesses:\n  - {name: a, command: [x]}\n", s)
                .find("r.yaml: lcm_url: undefined variable ${NOPE}"),
            std::string::npos);
  EXPECT_NE(resolveError("lcm_url: u://x\nprocesses:\n  - {name: a, command: [x], env: {E: \"${NOPE}\"}}\n", s)
                .find("r.yaml: processes[0] (a).env.E: undefined variable ${NOPE}"),
            std::string::npos);
  EXPECT_EQ(resolveError("lcm_url: u://x\ndefaults: {P: \"\"}\nprocesses:\n  - {name: a, command: [\"${P}\"]}\n", s),
            "r.yaml: processes[0] (a).command[0]: the program '${P}' expands to an empty string");
  EXPECT_EQ(resolveError("lcm_url: nonsense\nprocesses:\n  - {name: a, command: [x]}\n", s),
            "r.yaml: lcm_url: expected an LCM URL like udpm://239.255.76.67:7667?ttl=0, got 'nonsense'");
  LaunchSettings bad_env = s;
  bad_env.environment["LCM_DEFAULT_URL"] = "oops";
  EXPECT_EQ(resolveError(kMinimal, bad_env),
            "$LCM_DEFAULT_URL: expected an LCM URL like udpm://239.255.76.67:7667?ttl=0, got 'oops'");
  LaunchSettings bad_flag = s;
  bad_flag.lcm_url = "oops";
  EXPECT_EQ(resolveError(kMinimal, bad_flag),
            "--lcm-url: expected an LCM URL like udpm://239.255.76.67:7667?ttl=0, got 'oops'");
}

TEST(Deployment, DescriptionIsPastableShell) {
  EXPECT_EQ(shellQuote("plain-word_1.5,x=y:/a@b%+"), "plain-word_1.5,x=y:/a@b%+");
  EXPECT_EQ(shellQuote(""), "''");
  EXPECT_EQ(shellQuote("a b"), "'a b'");
  EXPECT_EQ(shellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(shellQuote("$x"), "'$x'");

  Deployment d;
  d.lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  d.processes.push_back(ProcessSpec{"sim", {"/b/lcdr-sim", "--mode", "lockstep"}, {"LCM_DEFAULT_URL=" + d.lcm_url}, true, {}, {}, {}, {}});
  d.processes.push_back(ProcessSpec{"echo", {"/bin/sh", "-c", "echo $$"}, {"LCM_DEFAULT_URL=" + d.lcm_url, "A=x y"}, false, {}, {}, {}, {}});
  EXPECT_EQ(describeDeployment(d),
            "lcm_url: udpm://239.255.76.67:7667?ttl=0\n"
            "sim (required): /b/lcdr-sim --mode lockstep\n"
            "echo (not required): A='x y' /bin/sh -c 'echo $$'\n");
}

}  // namespace
}  // namespace lcdr::launch
