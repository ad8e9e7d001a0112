// Test support: child processes that are always stopped (SIGTERM, then SIGKILL) when
// the test ends, pass or fail, and private LCM URLs so tests run in parallel without
// hearing each other.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace lcdr::testing {

/// A loopback multicast URL with ttl=0 on a port private to this test. `slot` must be
/// unique among the tests of the project (documented in tests/README or the caller).
std::string privateLcmUrl(int slot);

/// True while `pid` exists and is not a zombie (reaps it first if it is our child).
bool processAlive(pid_t pid);

/// The whole file as a string ("" if it cannot be read).
std::string readFile(const std::string& path);

/// The number after `"key": ` in JSON text (metrics.json); NaN for null. Throws
/// std::runtime_error naming the key if it is not there.
double jsonNumber(const std::string& json, const std::string& key);

/// Path of an executable in build/bin.
std::string binary(const std::string& name);

class ChildProcess {
 public:
  /// Starts argv[0] with the arguments; stdout and stderr go to `log_path` (appended).
  /// `env` entries "NAME=value" are added to the environment. Throws on failure.
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path,
               const std::vector<std::string>& env = {});
  ~ChildProcess();   // stop(): never leaves the child behind
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool running();
  /// Waits up to `timeout` for the child to exit; returns true and sets the exit status
  /// (WEXITSTATUS, or 128 + signal) if it did.
  bool wait(std::chrono::milliseconds timeout, int* exit_code = nullptr);
  /// SIGTERM, wait up to `grace`, then SIGKILL. Returns the exit code.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(2000));
  const std::string& logPath() const { return log_path_; }
  std::string log() const;

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int exit_code_ = -1;
  std::string log_path_;
};

/// Runs a command to completion, capturing stdout (stderr to stderr); returns the exit
/// code. Kills it after `timeout`.
int runCommand(const std::vector<std::string>& argv, std::string* stdout_text,
               std::chrono::milliseconds timeout = std::chrono::milliseconds(30000));

/// A fresh temporary directory under $TMPDIR (or /tmp), removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace lcdr::testing
