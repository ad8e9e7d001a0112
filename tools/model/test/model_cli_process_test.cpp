// Process-level tests of build/bin/lcdr-model: exit codes, stdout (JSON), stderr, the PNG.
// The binary is run with posix_spawn (no shell), its output captured in temporary files.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

#include "json_test_parser.h"

extern char** environ;

namespace lcdr::model_cli {
namespace {

using testing::Json;
using testing::JsonParser;

const std::string kBinary = std::string(LCDR_BINARY_DIR) + "/bin/lcdr-model";

struct ProcessResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string readFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

class TempDir {
 public:
  TempDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") +
                          "/lcdr-model-test-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Runs lcdr-model with `args`; `extra_env` entries ("NAME=value") are added to the
// environment.
ProcessResult run(const std::vector<std::string>& args, const std::vector<std::string>& extra_env = {}) {
  TempDir dir;
  const std::string out_path = dir.path() + "/stdout";
  const std::string err_path = dir.path() + "/stderr";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);

  std::vector<std::string> argv_s = {kBinary};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s(extra_env);
  for (char** e = environ; *e != nullptr; ++e) env_s.emplace_back(*e);
  std::vector<char*> envp;
  for (std::string& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);

  ProcessResult r;
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, kBinary.c_str(), &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    ADD_FAILURE() << "cannot run " << kBinary;
    return r;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = readFile(out_path);
  r.err = readFile(err_path);
  return r;
}

bool contains(const std::string& s, const std::string& needle) {
  return s.find(needle) != std::string::npos;
}

TEST(ModelCliProcess, IkAtTheCircleStart) {
  const ProcessResult r = run({"ik", "--pos", "0,0,-0.4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Json j = JsonParser::parse(r.out);
  ASSERT_EQ(j["cable_lengths"].size(), 9u);
  ASSERT_EQ(j["winch_lengths"].size(), 6u);
  ASSERT_EQ(j["unit_vectors"].size(), 9u);
  EXPECT_EQ(j["unit_vectors"][0].size(), 3u);
  EXPECT_NEAR(j["cable_lengths"][0].number, std::hypot(0.262, 0.4), 1e-12);
  EXPECT_NEAR(j["cable_lengths"][8].number, std::hypot(0.602, 0.59), 1e-12);
}

TEST(ModelCliProcess, BadPositionsExitWithCode2) {
  struct Case {
    std::vector<std::string> args;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {{"ik", "--pos", "0,0"}, "expected 3 comma-separated numbers X,Y,Z, got 2 values"},
      {{"ik", "--pos", "a,b,c"}, "\"a\" is not a number"},
      {{"ik", "--pos", ""}, "empty string"},
      {{"ik", "--pos", "0,0,-0.4,1"}, "got 4 values"},
      {{"tensions", "--pos", "nan,0,0"}, "NaN is not allowed"},
      {{"tensions", "--pos", "0,0,-0.4", "--force", "inf,0,0"}, "--force: \"inf\" is not finite"},
      {{"tensions", "--pos", "0,0,-0.4", "--tmin", "abc"}, "--tmin: \"abc\" is not a number"},
      {{"tensions", "--pos", "0,0,-0.4", "--tmin", "50", "--tmax", "40"}, "--tmax must be"},
      {{"ik", "--pos", "0,0,-0.4", "extra"}, "extra"},           // an extra value
      {{"ik", "--pos", "0,0,-0.4", "--pos", "0,0,-0.5"}, "pos"},  // given twice
      {{"ik"}, "--pos is required"},
      {{}, "subcommand"},
      {{"frobnicate"}, "A subcommand is required"},
      {{"fk", "--winch-lengths", "0.5,0.5,0.5"}, "expected 6 comma-separated numbers L1,...,L6"},
      {{"workspace", "--z", "0.5"}, "--z must lie in the workspace box"},
      {{"workspace", "--z", "-0.4", "--step", "0"}, "--step must be finite and > 0"},
  };
  for (const Case& c : cases) {
    std::string cmd;
    for (const std::string& a : c.args) cmd += " " + a;
    const ProcessResult r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.err;
    EXPECT_EQ(r.out, "") << cmd;
    EXPECT_TRUE(contains(r.err, c.needle)) << cmd << ": " << r.err;
  }
}

TEST(ModelCliProcess, ConfigErrorsExitWithCode2) {
  const ProcessResult r = run({"--config", "/nonexistent/lcdr.yaml", "ik", "--pos", "0,0,-0.4"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_TRUE(contains(r.err, "config error")) << r.err;
  EXPECT_TRUE(contains(r.err, "/nonexistent/lcdr.yaml")) << r.err;
  // --config may also follow the subcommand.
  EXPECT_EQ(run({"ik", "--pos", "0,0,-0.4", "--config", LCDR_DEFAULT_CONFIG}).exit_code, 0);
}

TEST(ModelCliProcess, Help) {
  const ProcessResult r = run({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* word : {"ik", "fk", "tensions", "workspace", "--config", "Exit codes"}) {
    EXPECT_TRUE(contains(r.out, word)) << word;
  }
  const ProcessResult sub = run({"workspace", "--help"});
  EXPECT_EQ(sub.exit_code, 0);
  EXPECT_TRUE(contains(sub.out, "--png"));
}

TEST(ModelCliProcess, FkWithInconsistentLengthsExitsWithCode1) {
  const ProcessResult r = run({"fk", "--winch-lengths", "0.1,0.1,0.1,0.1,0.1,0.1"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "inconsistent winch lengths")) << r.err;
  const Json j = JsonParser::parse(r.out);
  EXPECT_EQ(j["error"].text, "fk_inconsistent");
  EXPECT_TRUE(contains(j["message"].text, "do not meet"));
}

TEST(ModelCliProcess, FkOfIkOutput) {
  const Json ik = JsonParser::parse(run({"ik", "--pos", "0.05,-0.1,-0.5"}).out);
  std::string lengths;
  for (std::size_t w = 0; w < ik["winch_lengths"].size(); ++w) {
    lengths += (w ? "," : "") + ik["winch_lengths"][w].text;
  }
  const ProcessResult r = run({"fk", "--winch-lengths", lengths});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json fk = JsonParser::parse(r.out);
  EXPECT_NEAR(fk["position"][0].number, 0.05, 1e-9);
  EXPECT_NEAR(fk["position"][1].number, -0.1, 1e-9);
  EXPECT_NEAR(fk["position"][2].number, -0.5, 1e-9);
  EXPECT_LT(fk["residual_rms"].number, 1e-12);
}

TEST(ModelCliProcess, Tensions) {
  const ProcessResult ok = run({"tensions", "--pos", "0,0,-0.4"});
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const Json j = JsonParser::parse(ok.out);
  EXPECT_EQ(j["status"].text, "ok");
  EXPECT_NEAR(j["tensions"][0].number, 20.0, 1e-3);
  EXPECT_NEAR(j["tensions"][8].number, 38.461, 1e-3);
  EXPECT_EQ(j["at_min"].size(), 6u);

  const ProcessResult inf = run({"tensions", "--pos", "0,0,-0.4", "--force", "0,0,1e6"});
  EXPECT_EQ(inf.exit_code, 0) << inf.err;
  const Json k = JsonParser::parse(inf.out);
  EXPECT_EQ(k["status"].text, "infeasible");
  EXPECT_TRUE(k["tensions"].isNull());
}

bool isPng(const std::string& bytes) {
  return bytes.size() > 8 && bytes.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) == 0;
}

TEST(ModelCliProcess, WorkspaceWithPng) {
  TempDir dir;
  const std::string png = dir.path() + "/slice.png";
  const ProcessResult r = run({"workspace", "--z", "-0.4", "--step", "0.05", "--png", png});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = JsonParser::parse(r.out);
  EXPECT_EQ(j["points"].number, 169.0);
  EXPECT_GT(j["feasible"].number, 0.0);
  EXPECT_EQ(j["circle"]["feasible_samples"].number, j["circle"]["samples"].number);
  EXPECT_EQ(j["png"].text, png);
  EXPECT_TRUE(isPng(readFile(png))) << "not a PNG: " << png;
}

TEST(ModelCliProcess, WorkspaceWithoutGnuplotFailsClearly) {
  TempDir dir;
  const std::string png = dir.path() + "/slice.png";
  const ProcessResult r = run({"workspace", "--z", "-0.4", "--step", "0.1", "--png", png},
                    {"LCDR_GNUPLOT=/nonexistent/gnuplot"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "--png needs gnuplot")) << r.err;
  EXPECT_EQ(JsonParser::parse(r.out)["error"].text, "gnuplot_missing");
  EXPECT_EQ(readFile(png), "");
}

}  // namespace
}  // namespace lcdr::model_cli
