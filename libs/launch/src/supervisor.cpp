#include "lcdr/launch/supervisor.h"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include "lcdr/contract/messages.h"

extern char** environ;

namespace lcdr::launch {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// A line longer than this without a newline is forwarded in pieces.
constexpr std::size_t kMaxLineBytes = 64 * 1024;
// Output read from one child per poll turn, so that a chatty child cannot starve others.
constexpr std::size_t kMaxReadPerTurn = 256 * 1024;
// After SIGKILL, how long to wait for the kernel to deliver it before giving up.
constexpr milliseconds kKillWait{2000};
// Poll period while stopping.
constexpr milliseconds kStopTick{10};

std::atomic<int> g_stop_signal{0};

void onStopSignal(int signal) { g_stop_signal.store(signal); }
void onChildSignal(int) {}

std::vector<char*> cStrings(std::vector<std::string>& strings) {
  std::vector<char*> out;
  out.reserve(strings.size() + 1);
  for (auto& s : strings) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

// The supervisor's environment with `overrides` ("NAME=VALUE") replacing or adding.
std::vector<std::string> childEnvironment(const std::vector<std::string>& overrides) {
  std::vector<std::string> env;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) env.emplace_back(*e);
  for (const auto& o : overrides) {
    const std::string key = o.substr(0, o.find('=') + 1);
    bool replaced = false;
    for (auto& e : env) {
      if (e.compare(0, key.size(), key) == 0) {
        e = o;
        replaced = true;
      }
    }
    if (!replaced) env.push_back(o);
  }
  return env;
}

// In the child between fork and exec (async-signal-safe calls only): moves `fd` above
// the standard descriptors so that the dup2 calls below cannot overwrite it.
int aboveStdio(int fd) { return fd > STDERR_FILENO ? fd : ::fcntl(fd, F_DUPFD_CLOEXEC, STDERR_FILENO + 1); }

// What was refused, e.g. "SCHED_FIFO 20 refused (Operation not permitted: needs CAP_SYS_NICE
// or an RLIMIT_RTPRIO of 20); ".
std::string realtimeRefusal(const ProcessSpec& spec, int sched_errno, int affinity_errno) {
  std::string out;
  if (sched_errno != 0) {
    out += describePolicy(spec.realtime.policy, spec.realtime.priority) + " refused (" + std::strerror(sched_errno);
    if (sched_errno == EPERM)
      out += ": needs CAP_SYS_NICE or an RLIMIT_RTPRIO of " + std::to_string(spec.realtime.priority);
    out += "); ";
  }
  if (affinity_errno != 0) {
    RealtimeRequest cpus_only;
    cpus_only.cpus = spec.realtime.cpus;
    out += describeRealtime(cpus_only) + " refused (" + std::strerror(affinity_errno) + "); ";
  }
  return out;
}

}  // namespace

bool ExitStatus::exited() const { return WIFEXITED(wait_status); }
int ExitStatus::code() const { return WEXITSTATUS(wait_status); }
bool ExitStatus::signaled() const { return WIFSIGNALED(wait_status); }
int ExitStatus::signal() const { return WTERMSIG(wait_status); }

std::string ExitStatus::describe() const {
  if (exited()) return "exited with code " + std::to_string(code());
  if (signaled()) return "was killed by " + signalName(signal()) + (WCOREDUMP(wait_status) ? " (core dumped)" : "");
  return "ended with wait status " + std::to_string(wait_status);
}

std::string signalName(int signal) {
  const char* abbrev = ::sigabbrev_np(signal);
  if (abbrev == nullptr) return "signal " + std::to_string(signal);
  return std::string("SIG") + abbrev;
}

namespace {
std::string gethostnameOr(const std::string& fallback) {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0 || buf[0] == 0) return fallback;
  return buf;
}
}  // namespace

Supervisor::Supervisor(std::vector<ProcessSpec> processes, SupervisorOptions options)
    : options_(options), own_host_(options.own_host.empty() ? gethostnameOr("unknown") : options.own_host) {
  children_.reserve(processes.size());
  for (auto& p : processes) {
    Child c;
    c.spec = std::move(p);
    children_.push_back(std::move(c));
  }
}

Supervisor::~Supervisor() { stop(); }

void Supervisor::start() {
  if (started_ || stopped_) throw LaunchError("Supervisor::start() called twice or after stop()");
  started_ = true;
  for (auto& child : children_) {
    try {
      spawn(child);
    } catch (const LaunchError& e) {
      ending_ = Ending::kStartFailed;
      ending_reason_ = e.what();
      stop();
      throw;
    }
  }
}

void Supervisor::spawn(Child& child) {
  const ProcessSpec& spec = child.spec;
  const std::string who = "cannot start '" + spec.name + "'";
  if (spec.argv.empty() || spec.argv[0].empty()) throw LaunchError(who + ": empty command");
  if (spec.argv[0].find('/') == std::string::npos)
    throw LaunchError(who + ": program '" + spec.argv[0] + "' was not found in PATH");

  // Everything the child needs is prepared here: after fork() it may not allocate.
  std::vector<std::string> args = spec.argv;
  std::vector<std::string> env = childEnvironment(spec.env);
  std::vector<char*> c_args = cStrings(args);
  std::vector<char*> c_env = cStrings(env);

  int out[2];
  int err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw LaunchError(who + ": pipe: " + std::strerror(errno));
  if (::pipe2(err, O_CLOEXEC) != 0) {
    const int e = errno;
    ::close(out[0]);
    ::close(out[1]);
    throw LaunchError(who + ": pipe: " + std::strerror(e));
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t parent = ::getpid();
  // The real-time request, ready for the child (no allocation after fork).
  const RealtimeRequest& rt = spec.realtime;
  const int rt_policy = rt.policy == SchedPolicy::kFifo ? SCHED_FIFO
                        : rt.policy == SchedPolicy::kRr ? SCHED_RR
                                                        : SCHED_OTHER;
  sched_param rt_param{};
  rt_param.sched_priority = rt.realtimePolicy() ? rt.priority : 0;
  cpu_set_t rt_cpus;
  CPU_ZERO(&rt_cpus);
  for (const int cpu : rt.cpus) CPU_SET(cpu, &rt_cpus);

  const pid_t pid = ::fork();
  if (pid == 0) {
    // The child: async-signal-safe calls only.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);   // the supervisor died before prctl
    ::setpgid(0, 0);
    for (int s = 1; s < NSIG; ++s) ::signal(s, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    const int w = aboveStdio(out[1]);
    const int e = aboveStdio(err[1]);
    const int n = null_fd >= 0 ? aboveStdio(null_fd) : -1;
    if (n >= 0) ::dup2(n, STDIN_FILENO);
    else ::close(STDIN_FILENO);
    ::dup2(w, STDOUT_FILENO);
    ::dup2(w, STDERR_FILENO);
    // Scheduling and affinity on itself, kept across exec. A refusal leaves the child as
    // it was (the fallback); the errnos go to the parent first, then exec's if it fails.
    // A real-time policy is only tried here (the permission, reported as before); the program
    // then starts at normal priority and raises itself once loaded and locked (lcmio/realtime.h:
    // it inherits the same permission, CAP_SYS_NICE or RLIMIT_RTPRIO), so that a (re)starting
    // process's 40-60 ms of loading never starves the running loop on its CPU.
    int rt_errno[2] = {0, 0};
    if (rt.policy != SchedPolicy::kInherit && ::sched_setscheduler(0, rt_policy, &rt_param) != 0) rt_errno[0] = errno;
    if (rt.realtimePolicy() && rt_errno[0] == 0) {
      sched_param normal{};
      ::sched_setscheduler(0, SCHED_OTHER, &normal);
    }
    if (!rt.cpus.empty() && ::sched_setaffinity(0, sizeof rt_cpus, &rt_cpus) != 0) rt_errno[1] = errno;
    ssize_t sent = ::write(e, rt_errno, sizeof rt_errno);
    (void)sent;
    ::execve(c_args[0], c_args.data(), c_env.data());
    const int code = errno;
    ssize_t ignored = ::write(e, &code, sizeof code);
    (void)ignored;
    ::_exit(127);
  }

  const int fork_errno = errno;
  ::close(out[1]);
  ::close(err[1]);
  if (null_fd >= 0) ::close(null_fd);
  if (pid < 0) {
    ::close(out[0]);
    ::close(err[0]);
    throw LaunchError(who + ": fork: " + std::strerror(fork_errno));
  }
  ::setpgid(pid, pid);   // also here, so the group exists whichever runs first

  // The child writes two ints (the errnos of its scheduling and affinity calls), then exec()
  // closes err[1] (O_CLOEXEC): EOF after them means the program runs, a third int is exec's errno.
  int report[3] = {0, 0, 0};
  std::size_t got = 0;
  while (got < sizeof report) {
    const ssize_t n = ::read(err[0], reinterpret_cast<char*>(report) + got, sizeof report - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(err[0]);
  const int exec_errno = report[2];
  if (got > 2 * sizeof(int)) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    ::close(out[0]);
    throw LaunchError(who + ": " + spec.argv[0] + ": " + std::strerror(exec_errno));
  }

  ::fcntl(out[0], F_SETFL, ::fcntl(out[0], F_GETFL) | O_NONBLOCK);
  child.pid = pid;
  child.out_fd = out[0];
  child.running = true;
  child.group_live = true;
  child.exit.reset();
  child.started_at = Clock::now();
  child.last_heartbeat.reset();
  child.heartbeat_state = -1;
  child.instance_id.clear();
  child.stalled = false;
  child.stall_reported = false;
  if (got >= 2 * sizeof(int) && (report[0] != 0 || report[1] != 0) && !child.realtime_reported) {
    child.realtime_reported = true;
    print("lcdr-launch: WARNING: " + realtimeRefusal(spec, report[0], report[1]) + "'" + spec.name + "' (pid " +
          std::to_string(pid) + ") runs without it (deploy/README.md, real-time settings)");
  }
}

bool Supervisor::poll(milliseconds timeout) {
  if (!started_ || stopping_ || ending_ != Ending::kRunning) return false;
  waitForOutput(timeout);
  reap(/*report=*/true);
  superviseTimers();
  return ending_ == Ending::kRunning;
}

namespace {

std::string seconds(milliseconds ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", ms.count() * 1e-3);
  return buf;
}


}  // namespace

milliseconds restartDelay(const RestartSpec& spec, int restart) {
  milliseconds d = spec.backoff;
  for (int i = 1; i < restart && d < spec.max_backoff; ++i) d *= 2;
  return std::min(d, spec.max_backoff);
}

void Supervisor::superviseTimers() {
  const auto now = Clock::now();
  for (auto& c : children_) {
    if (c.restart_at && now >= *c.restart_at && ending_ == Ending::kRunning && !stopping_) {
      c.restart_at.reset();
      ++c.restarts;
      if (c.group_live) ::kill(-c.pid, SIGKILL);   // nothing of the old one may linger
      try {
        spawn(c);
        print("lcdr-launch: restarted '" + c.spec.name + "' (pid " + std::to_string(c.pid) + "), restart " +
              std::to_string(c.restarts) + " of " + std::to_string(c.spec.restart.limit));
      } catch (const LaunchError& e) {
        print(std::string("lcdr-launch: ") + e.what());
        if (c.spec.required && ending_ == Ending::kRunning) {
          ending_ = Ending::kRequiredFailed;
          ending_reason_ = std::string("required process could not be restarted: ") + e.what();
        }
      }
      continue;
    }
    if (!c.running || c.spec.heartbeat_timeout.count() <= 0 || c.stalled) continue;
    if (c.last_heartbeat) {
      const auto silent = std::chrono::duration_cast<milliseconds>(now - *c.last_heartbeat);
      if (silent > c.spec.heartbeat_timeout) failed(c, "stopped heart-beating (none for " + seconds(silent) + ")");
    } else {
      const auto up = std::chrono::duration_cast<milliseconds>(now - c.started_at);
      if (up > c.spec.startup_timeout) failed(c, "sent no HEARTBEAT within " + seconds(c.spec.startup_timeout) +
                                                     " of its start");
    }
  }
}

void Supervisor::failed(Child& c, const std::string& what) {
  const std::string who = "'" + c.spec.name + "' (pid " + std::to_string(c.pid) + ")";
  if (c.spec.restart.on_failure && c.restarts < c.spec.restart.limit) {
    // A hung process may not answer SIGTERM: kill it; its exit schedules the restart.
    print("lcdr-launch: " + who + " " + what + "; killing it to restart it");
    c.stalled = true;
    ::kill(-c.pid, SIGKILL);
    return;
  }
  if (c.spec.required) {
    if (ending_ == Ending::kRunning || ending_ == Ending::kRequiredFinished) {
      ending_ = Ending::kRequiredFailed;
      ending_reason_ = "required process " + who + " " + what;
    }
    print("lcdr-launch: required process " + who + " " + what +
          (c.spec.restart.on_failure ? " (restart limit reached)" : "") + "; stopping the deployment");
    c.stalled = true;
    return;
  }
  if (!c.stall_reported) {
    print("lcdr-launch: process " + who + " " + what + "; it is not required, the others keep running");
    c.stall_reported = true;
  }
}

bool Supervisor::heartbeat(const HeartbeatSource& source, int state) {
  if (stopping_) return false;
  Child* child = nullptr;
  bool impostor = false;
  for (auto& c : children_) {
    if (!c.running) continue;
    const bool same_process = source.host == own_host_ && source.pid == c.pid;
    if (!c.instance_id.empty()) {
      if (source.instance_id == c.instance_id) child = &c;
      else if (same_process) impostor = true;
    } else if (same_process) {
      child = &c;
    }
  }
  if (child == nullptr) {
    ++(impostor ? impostor_heartbeats_ : foreign_heartbeats_);
    return false;
  }
  if (child->instance_id.empty()) child->instance_id = source.instance_id;
  child->last_heartbeat = Clock::now();
  if (child->stall_reported) {
    print("lcdr-launch: '" + child->spec.name + "' is heart-beating again");
    child->stall_reported = false;
  }
  if (state != child->heartbeat_state) {
    const std::string who = "'" + child->spec.name + "' (pid " + std::to_string(child->pid) + ")";
    if (child->heartbeat_state >= 0 || state != 0)
      print("lcdr-launch: " + who + " is " + contract::heartbeatStateName(state) +
            (child->heartbeat_state >= 0 ? std::string(" (was ") + contract::heartbeatStateName(child->heartbeat_state) + ")"
                                         : std::string()));
    child->heartbeat_state = state;
  }
  return true;
}

std::string Supervisor::statusLine() const {
  std::string line;
  for (const auto& c : children_) {
    if (!line.empty()) line += " | ";
    line += c.spec.name + " ";
    if (c.running) {
      line += c.spec.heartbeat_timeout.count() > 0 ? (c.heartbeat_state >= 0 ? contract::heartbeatStateName(c.heartbeat_state)
                                                                              : "no heartbeat yet")
                                                   : "running";
      line += " pid " + std::to_string(c.pid);
    } else if (c.restart_at) {
      line += "restarting";
    } else {
      line += c.exit ? c.exit->describe() : std::string("not started");
    }
    if (c.restarts > 0) line += " (" + std::to_string(c.restarts) + (c.restarts == 1 ? " restart)" : " restarts)");
  }
  return line;
}

void Supervisor::waitForOutput(milliseconds timeout) {
  std::vector<pollfd> fds;
  std::vector<Child*> owners;
  for (auto& c : children_) {
    if (c.out_fd < 0) continue;
    fds.push_back(pollfd{c.out_fd, POLLIN, 0});
    owners.push_back(&c);
  }
  const int timeout_ms = static_cast<int>(std::max<milliseconds::rep>(0, timeout.count()));
  const int ready = ::poll(fds.data(), fds.size(), timeout_ms);   // EINTR (a signal): just return
  if (ready <= 0) return;
  for (std::size_t i = 0; i < fds.size(); ++i) {
    if (fds[i].revents != 0) readOutput(*owners[i], /*drain=*/false);
  }
}

void Supervisor::readOutput(Child& child, bool drain) {
  char buf[16384];
  std::size_t total = 0;
  while (child.out_fd >= 0 && (drain || total < kMaxReadPerTurn)) {
    const ssize_t n = ::read(child.out_fd, buf, sizeof buf);
    if (n > 0) {
      forward(child, buf, static_cast<std::size_t>(n));
      total += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) closeOutput(child);   // EOF: every writer has gone
    break;                            // EAGAIN: nothing more for now
  }
}

void Supervisor::closeOutput(Child& child) {
  if (child.out_fd < 0) return;
  ::close(child.out_fd);
  child.out_fd = -1;
  if (!child.partial.empty()) {   // a last line without its newline
    write("[" + child.spec.name + "] " + child.partial + "\n");
    child.partial.clear();
  }
}

void Supervisor::forward(Child& child, const char* data, std::size_t size) {
  const std::string prefix = "[" + child.spec.name + "] ";
  std::string text;
  std::size_t begin = 0;
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] != '\n') continue;
    text += prefix;
    text += child.partial;
    text.append(data + begin, i - begin);
    text += '\n';
    child.partial.clear();
    begin = i + 1;
  }
  child.partial.append(data + begin, size - begin);
  while (child.partial.size() >= kMaxLineBytes) {
    text += prefix + child.partial.substr(0, kMaxLineBytes) + "\n";
    child.partial.erase(0, kMaxLineBytes);
  }
  if (!text.empty()) write(text);
}

void Supervisor::reap(bool report) {
  for (auto& c : children_) {
    if (c.pid <= 0) continue;
    int status = 0;
    if (c.running) {
      const pid_t r = ::waitpid(c.pid, &status, WNOHANG);
      if (r == c.pid) {
        onExit(c, ExitStatus{status}, report);
      } else if (r < 0 && errno == ECHILD) {   // reaped by someone else in this process
        c.running = false;
        readOutput(c, /*drain=*/true);
        closeOutput(c);
        print("lcdr-launch: '" + c.spec.name + "' (pid " + std::to_string(c.pid) +
              ") was reaped outside the supervisor; its exit status is unknown");
        if (c.spec.required && !stopping_ && ending_ != Ending::kRequiredFailed) {
          ending_ = Ending::kRequiredFailed;
          ending_reason_ = "required process '" + c.spec.name + "' was reaped outside the supervisor";
        }
      }
    }
    if (!c.running && c.group_live) {
      // Members left behind by an exited child: reap those that are ours (as child
      // subreaper), and notice when the group is empty.
      while (::waitpid(-c.pid, &status, WNOHANG) > 0) {
      }
      if (::kill(-c.pid, 0) != 0 && errno == ESRCH) c.group_live = false;
    }
  }
}

void Supervisor::onExit(Child& child, ExitStatus status, bool report) {
  child.running = false;
  child.exit = status;
  readOutput(child, /*drain=*/true);   // its last words come before the report
  closeOutput(child);
  ::kill(-child.pid, SIGTERM);        // anything it left in its group goes too
  if (::kill(-child.pid, 0) != 0 && errno == ESRCH) child.group_live = false;
  if (!report) return;

  const std::string who = "'" + child.spec.name + "' (pid " + std::to_string(child.pid) + ")";
  if (stopping_) {
    print("lcdr-launch: " + who + " " + status.describe());
    return;
  }
  // Restart on failure, unless the deployment is already ending.
  if ((!status.success() || child.stalled) && child.spec.restart.on_failure && ending_ == Ending::kRunning) {
    const std::string how = status.describe() + (child.stalled ? " (it had stopped heart-beating)" : "");
    if (child.restarts < child.spec.restart.limit) {
      const milliseconds delay = restartDelay(child.spec.restart, child.restarts + 1);
      child.restart_at = Clock::now() + delay;
      print("lcdr-launch: " + who + " " + how + "; restarting it in " + seconds(delay) + " (restart " +
            std::to_string(child.restarts + 1) + " of " + std::to_string(child.spec.restart.limit) + ")");
      return;
    }
    print("lcdr-launch: " + who + " " + how + "; restart limit (" + std::to_string(child.spec.restart.limit) +
          ") reached");
  }
  if (child.spec.required) {
    const std::string reason = "required process " + who + " " + status.describe();
    if (status.success()) {
      if (ending_ == Ending::kRunning) {
        ending_ = Ending::kRequiredFinished;
        ending_reason_ = reason;
      }
      print("lcdr-launch: " + reason + " (finished); stopping the deployment");
    } else {
      if (ending_ != Ending::kRequiredFailed) {   // a failure outranks a finish
        ending_ = Ending::kRequiredFailed;
        ending_reason_ = reason;
      }
      print("lcdr-launch: " + reason + "; stopping the deployment");
    }
    return;
  }
  print("lcdr-launch: process " + who + " " + status.describe() +
        "; it is not required, the others keep running");
  bool any_running = false;
  for (const auto& c : children_) any_running = any_running || c.running || c.restart_at.has_value();
  if (!any_running && ending_ == Ending::kRunning) {
    ending_ = Ending::kAllExited;
    ending_reason_ = "every process has exited";
  }
}

void Supervisor::signalGroups(int signal) {
  for (auto& c : children_) {
    if (c.pid > 0 && (c.running || c.group_live)) ::kill(-c.pid, signal);
  }
}

bool Supervisor::allGone() {
  for (const auto& c : children_) {
    if (c.running || c.group_live) return false;
  }
  return true;
}

void Supervisor::stop(const std::string& reason) {
  if (stopped_) return;
  stopped_ = true;
  stopping_ = true;
  if (!started_) return;
  if (!reason.empty()) print("lcdr-launch: " + reason + "; stopping the deployment");
  if (ending_ == Ending::kRunning) {
    ending_ = Ending::kStopRequested;
    ending_reason_ = reason.empty() ? "stop requested" : reason;
  }

  reap(/*report=*/true);
  signalGroups(SIGTERM);
  const auto deadline = Clock::now() + options_.stop_grace;
  while (!allGone() && Clock::now() < deadline) {
    waitForOutput(kStopTick);
    reap(/*report=*/true);
  }
  if (!allGone()) {
    for (const auto& c : children_) {
      if (c.running) {
        print("lcdr-launch: '" + c.spec.name + "' (pid " + std::to_string(c.pid) + ") did not stop within " +
              std::to_string(options_.stop_grace.count()) + " ms; sending SIGKILL");
      }
    }
    signalGroups(SIGKILL);
    const auto kill_deadline = Clock::now() + kKillWait;
    while (!allGone() && Clock::now() < kill_deadline) {
      waitForOutput(kStopTick);
      reap(/*report=*/true);
    }
  }
  for (auto& c : children_) {
    closeOutput(c);
    if (c.running) {
      print("lcdr-launch: '" + c.spec.name + "' (pid " + std::to_string(c.pid) +
            ") is still running after SIGKILL");
    } else if (c.group_live) {
      print("lcdr-launch: process group " + std::to_string(c.pid) + " of '" + c.spec.name +
            "' still has members (zombies of a parent that does not reap them?)");
    }
  }
  print("lcdr-launch: all processes stopped; exit code " + std::to_string(exitCode()) + " (" + ending_reason_ + ")");
}

int Supervisor::exitCode() const {
  switch (ending_) {
    case Ending::kRequiredFailed:
    case Ending::kStartFailed:
      return 1;
    case Ending::kAllExited:
      for (const auto& c : children_) {
        if (c.exit && !c.exit->success()) return 1;
      }
      return 0;
    default:
      return 0;
  }
}

std::vector<Supervisor::ProcessInfo> Supervisor::processes() const {
  std::vector<ProcessInfo> out;
  for (const auto& c : children_)
    out.push_back(ProcessInfo{c.spec.name, c.pid, c.running, c.exit, c.restarts, c.restart_at.has_value(),
                              c.heartbeat_state, c.instance_id});
  return out;
}

std::string Supervisor::startedLine() const {
  std::string line;
  for (const auto& c : children_) {
    if (!line.empty()) line += ", ";
    line += c.spec.name + " (pid " + std::to_string(c.pid) + ")";
  }
  return line;
}

void Supervisor::print(const std::string& line) { write(line + "\n"); }

void Supervisor::write(const std::string& text) {
  if (output_broken_) return;
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(options_.output_fd, text.data() + done, text.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && errno == EAGAIN) {
      pollfd p{options_.output_fd, POLLOUT, 0};
      ::poll(&p, 1, 100);
    } else {
      output_broken_ = true;   // EPIPE etc.: keep supervising, drop the output
      return;
    }
  }
}

void installSignalHandlers() {
  struct sigaction stop_action {};
  stop_action.sa_handler = onStopSignal;
  sigemptyset(&stop_action.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(s, &stop_action, nullptr);
  struct sigaction child_action {};
  child_action.sa_handler = onChildSignal;
  child_action.sa_flags = SA_NOCLDSTOP;
  sigemptyset(&child_action.sa_mask);
  ::sigaction(SIGCHLD, &child_action, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
}

int pendingStopSignal() { return g_stop_signal.load(); }

void becomeChildSubreaper() { ::prctl(PR_SET_CHILD_SUBREAPER, 1); }

}  // namespace lcdr::launch
