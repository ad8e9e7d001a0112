// Starting a child process whose output goes to a log file: lcdr-run's deployment, lcdr-sweep's
// jobs and the tests' children all start this way (the supervisor's children, with real-time
// settings applied before exec, start in supervisor.cpp).
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace lcdr::launch {

struct SpawnOptions {
  std::vector<std::string> extra_env;   ///< "NAME=VALUE" over this process's environment
  bool append = false;                  ///< append to the log instead of truncating it
};

/// Starts argv[0] (a path) with argv, stdout and stderr into `log_path`, stdin from /dev/null.
/// Returns the child's pid; the caller waits for it. Throws std::runtime_error naming the
/// program and the reason when it cannot be started.
pid_t spawnLogged(const std::vector<std::string>& argv, const std::string& log_path, const SpawnOptions& options = {});

}  // namespace lcdr::launch
