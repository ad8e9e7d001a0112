// Supervisor: starts a deployment's processes, forwards their output line by line with
// a "[name] " prefix, notices who exits, and stops them all without leaving any behind.
//
// Process model (Linux):
//   - each child is fork/exec'd into its own process group (pgid = its pid), with stdin
//     on /dev/null and stdout+stderr on one pipe to the supervisor (so their order is
//     kept), PR_SET_PDEATHSIG = SIGTERM (it gets SIGTERM if the supervisor's thread dies,
//     even by SIGKILL), an empty signal mask and default signal dispositions;
//   - signals go to the whole group (kill(-pgid)), so a shell's children go too;
//   - stop: SIGTERM to every group, up to `stop_grace` for them to exit while their
//     output is still forwarded, then SIGKILL; every child is reaped before stop()
//     returns. With becomeChildSubreaper(), orphaned grandchildren are reaped as well.
//   - the children's stdout is a pipe: C stdio buffers it fully, so a child that wants
//     its lines to appear at once writes to stderr or flushes.
// Run-time problems (a child dying, a broken stdout) never throw: they are reported as
// "lcdr-launch: ..." lines on the output and decide the exit code.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "lcdr/launch/realtime.h"

namespace lcdr::launch {

/// A process could not be started (exec failed, no such program): exit code 1.
class LaunchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What to do when a process fails (exits non-zero, is killed, or stops heart-beating).
struct RestartSpec {
  bool on_failure = false;                          // false: never restart
  int limit = 3;                                    // restarts allowed in the deployment's life
  std::chrono::milliseconds backoff{500};           // delay before the first restart, doubled each time
  std::chrono::milliseconds max_backoff{10000};     // cap of the delay
};

/// The delay before restart number `restart` (1 = the first): backoff * 2^(restart-1),
/// capped at max_backoff.
std::chrono::milliseconds restartDelay(const RestartSpec& spec, int restart);

/// One process to run.
struct ProcessSpec {
  std::string name;                 // the output prefix "[name] " and the name in reports
  std::vector<std::string> argv;    // argv[0] is the program's path (it must contain a '/')
  std::vector<std::string> env;     // "NAME=VALUE" set over the supervisor's environment
  bool required = true;             // its exit (even with 0) ends the deployment
  RestartSpec restart;
  /// HEARTBEAT watching (fed through Supervisor::heartbeat): a process silent for longer
  /// than heartbeat_timeout, or with no heartbeat within startup_timeout of its start, has
  /// failed. 0 = not watched (a program that does not publish HEARTBEAT).
  std::chrono::milliseconds heartbeat_timeout{0};
  std::chrono::milliseconds startup_timeout{10000};
  /// Scheduling and affinity set in the child before exec; memory locking is asked for
  /// through the environment (realtime.h). A refusal is reported once per process.
  RealtimeRequest realtime;
};

/// A decoded wait() status.
struct ExitStatus {
  int wait_status = 0;

  bool exited() const;       // by exit(); code() is valid
  int code() const;
  bool signaled() const;     // by a signal; signal() is valid
  int signal() const;
  bool success() const { return exited() && code() == 0; }
  /// "exited with code 3", "was killed by SIGKILL".
  std::string describe() const;
};

/// "SIGTERM" for 15; "signal 99" for an unknown number.
std::string signalName(int signal);

/// Why the deployment ended.
enum class Ending {
  kRunning,            // not ended yet
  kStopRequested,      // stop() was called (signal, or the owner's decision): exit code 0
  kRequiredFinished,   // a required process exited with 0: exit code 0
  kRequiredFailed,     // a required process exited non-zero or by a signal: exit code 1
  kAllExited,          // only non-required processes, and all of them exited: 0 if all with 0
  kStartFailed,        // start() could not start a process: exit code 1
};

struct SupervisorOptions {
  std::chrono::milliseconds stop_grace{3000};   // SIGTERM -> SIGKILL
  int output_fd = STDOUT_FILENO;                // prefixed lines and reports go here
  std::string own_host{};                       // this host's name as HEARTBEAT.host has it; "" = gethostname()
};

/// Who sent a HEARTBEAT: heartbeat_t's identity fields (validated by the caller, see
/// contract::validateHeartbeat). PIDs repeat across hosts (and pid namespaces), names repeat
/// across deployments, so a child is matched by host and pid only until its instance id is
/// learned, and by the instance id from then on; never by name.
struct HeartbeatSource {
  std::string host;          // heartbeat_t::host
  pid_t pid = 0;             // heartbeat_t::pid
  std::string instance_id;   // heartbeat_t::instance_id, "<boot id>:<pid>:<start>"
  std::string name;          // heartbeat_t::name (reports only)
};

class Supervisor {
 public:
  struct ProcessInfo {
    std::string name;
    pid_t pid = -1;                     // -1 before start(); the newest after a restart
    bool running = false;
    std::optional<ExitStatus> exit;     // once reaped (the last exit, after restarts)
    int restarts = 0;
    bool restart_pending = false;       // failed; waiting for its back-off to start again
    int heartbeat_state = -1;           // heartbeat_t::STATE_* of its last HEARTBEAT, -1 none yet
    std::string instance_id;            // learned from its first HEARTBEAT ("" none yet)
  };

  explicit Supervisor(std::vector<ProcessSpec> processes, SupervisorOptions options = {});
  ~Supervisor();   // stop(): never leaves a child behind
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Starts every process, in order. Throws LaunchError naming the process and the
  /// program if one cannot be started, after stopping the ones already started.
  void start();

  /// One turn of the event loop: waits up to `timeout` for output, forwards complete
  /// lines, reaps the children that exited and reports them (a required one ends the
  /// deployment; a non-required one is reported and the others keep running). Returns
  /// false once the deployment has ended (see ending()). A signal cuts the wait short.
  bool poll(std::chrono::milliseconds timeout);

  /// A HEARTBEAT from `source` in state `state` (heartbeat_t::STATE_*), received now. It is
  /// a child's when its instance id is the one learned for that child, or, before one is
  /// learned, when its host is this host and its pid the child's pid (a child behind a shell
  /// that does not exec is therefore not matched: its HEARTBEAT pid is not the child's).
  /// Anything else (other hosts, other deployments, a stale instance) is counted in
  /// foreignHeartbeats() and otherwise ignored. Returns true if it was matched.
  bool heartbeat(const HeartbeatSource& source, int state);
  /// HEARTBEATs that matched no child, and the ones with a child's host and pid but another
  /// instance id than the one learned (a stale or spoofed sender).
  std::int64_t foreignHeartbeats() const { return foreign_heartbeats_; }
  std::int64_t impostorHeartbeats() const { return impostor_heartbeats_; }
  const std::string& ownHost() const { return own_host_; }

  /// One line with each process's state: "sim RUNNING pid 12 | estimator DEGRADED pid 13
  /// (1 restart) | ...".
  std::string statusLine() const;

  /// Stops every process (see the header comment) and reports how each one ended.
  /// `reason` ("received SIGTERM") is printed first if not empty. Idempotent.
  void stop(const std::string& reason = "");

  Ending ending() const { return ending_; }
  /// 0, or 1 if a process could not be started, a required process failed, or (with
  /// only non-required processes) any process failed.
  int exitCode() const;
  /// What ended the deployment, e.g. "required process 'sim' (pid 12) exited with code 3".
  const std::string& endingReason() const { return ending_reason_; }

  std::vector<ProcessInfo> processes() const;
  /// "sim (pid 12), estimator (pid 13)".
  std::string startedLine() const;
  /// Writes one line of the supervisor's own (a '\n' is added) to the output, in order
  /// with the forwarded ones.
  void print(const std::string& line);

 private:
  struct Child {
    ProcessSpec spec;
    pid_t pid = -1;              // also its process group id
    int out_fd = -1;             // read end of its stdout+stderr pipe, non-blocking
    std::string partial;         // output after its last newline
    bool running = false;        // not reaped yet
    bool group_live = false;     // its process group may still have members
    std::optional<ExitStatus> exit;
    int restarts = 0;
    std::optional<std::chrono::steady_clock::time_point> restart_at;   // a restart is pending
    std::chrono::steady_clock::time_point started_at;
    std::optional<std::chrono::steady_clock::time_point> last_heartbeat;
    int heartbeat_state = -1;
    std::string instance_id;     // learned from its first HEARTBEAT; cleared at each (re)start
    bool stalled = false;        // killed for not heart-beating
    bool stall_reported = false; // (not restartable, not required): reported once
    bool realtime_reported = false;   // a refused real-time setting: reported once
  };

  void spawn(Child& child);
  void superviseTimers();
  void failed(Child& child, const std::string& what);
  void waitForOutput(std::chrono::milliseconds timeout);
  void readOutput(Child& child, bool drain);
  void closeOutput(Child& child);
  void forward(Child& child, const char* data, std::size_t size);
  void reap(bool report);
  void onExit(Child& child, ExitStatus status, bool report);
  void signalGroups(int signal);
  bool allGone();
  void write(const std::string& text);

  std::vector<Child> children_;
  SupervisorOptions options_;
  std::string own_host_;
  std::int64_t foreign_heartbeats_ = 0;
  std::int64_t impostor_heartbeats_ = 0;
  bool started_ = false;
  bool stopping_ = false;
  bool stopped_ = false;
  bool output_broken_ = false;
  Ending ending_ = Ending::kRunning;
  std::string ending_reason_;
};

/// For the launcher's main(): SIGINT, SIGTERM and SIGHUP record the signal (see
/// pendingStopSignal()); SIGCHLD interrupts Supervisor::poll so an exit is seen at
/// once; SIGPIPE is ignored (children get default dispositions back).
void installSignalHandlers();
/// The last stop signal received (SIGINT, SIGTERM, SIGHUP), 0 if none.
int pendingStopSignal();

/// Makes this process the reaper of its orphaned descendants (PR_SET_CHILD_SUBREAPER),
/// so grandchildren left by a child are reaped by the supervisor.
void becomeChildSubreaper();

}  // namespace lcdr::launch
