// lcdr-spy: lcm-spy on the deployment's LCM URL, with the project's types.
//
// Starts the Java class lcm.spy.Spy directly (Debian's /usr/bin/lcm-spy wrapper passes
// -Xincgc, which Java 17 refuses) with lcm.jar, jchart2d.jar and the project's
// lcdr_lcmtypes.jar on the class path, so every lcdr channel decodes (no "??" type).
// The URL is --lcm-url, else $LCM_DEFAULT_URL, else lcdr::kDefaultLcmUrl, as for every
// LCDR process (lcdr::lcmio::lcmUrl). java is exec'd in place of lcdr-spy, so signals
// (Ctrl-C, SIGTERM from a supervisor) reach it directly.
//
// --check SECONDS runs the headless check (SpyCheck.java) instead of the window: it
// resolves and decodes every channel's messages as lcm-spy does and prints its table.
// --print-command prints the command instead of running it.
//
// Exit codes: 2 bad arguments (a missing jar, java, display, a bad URL); otherwise java's.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lcdr/channels.h"
#include "lcdr/cli/service.h"

namespace {

constexpr const char* kProgram = "lcdr-spy";

struct UsageError {
  std::string message;
};

bool isRegularFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool isExecutable(const std::string& path) { return isRegularFile(path) && ::access(path.c_str(), X_OK) == 0; }

// Directory of this executable (build/bin or <prefix>/bin), "" if unknown.
std::string ownDirectory() {
  std::vector<char> buf(4096);
  const ssize_t n = ::readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n <= 0) return "";
  std::string path(buf.data(), static_cast<std::size_t>(n));
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

// A jar of the project: in the executable's tree (<bin>/../share/java/NAME, which is
// both build/share/java and <prefix>/share/java), else where the build put it.
std::string projectJar(const std::string& name, const std::string& built) {
  const std::string dir = ownDirectory();
  const auto slash = dir.rfind('/');
  if (slash != std::string::npos && slash > 0) {
    const std::string beside = dir.substr(0, slash) + "/share/java/" + name;
    if (isRegularFile(beside)) return beside;
  }
  return built;
}

void requireJar(const std::string& option, const std::string& path, const std::string& hint) {
  if (path.empty()) throw UsageError{option + ": no jar configured; " + hint};
  if (!isRegularFile(path)) throw UsageError{option + ": '" + path + "' is not a file; " + hint};
}

// An LCM URL: "provider://...", the provider a lower-case word (udpm, memq, file, tcpq),
// nothing blank. lcm itself reports an unknown provider when it starts.
void requireUrl(const std::string& url) {
  const auto sep = url.find("://");
  bool ok = sep != std::string::npos && sep > 0;
  for (std::size_t i = 0; ok && i < sep; ++i) {
    const char c = url[i];
    ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.';
  }
  for (const char c : url) ok = ok && c != ' ' && c != '\t' && c != '\n' && c != '\r';
  if (!ok) {
    throw UsageError{"--lcm-url: '" + url +
                     "' is not an LCM URL (expected PROVIDER://ADDRESS, e.g. udpm://239.255.76.67:7667?ttl=0)"};
  }
}

std::string shellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                                        "-_./:=,+@%") == std::string::npos) {
    return s;
  }
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

}  // namespace

int main(int argc, char** argv) {
  std::string lcm_url;
  std::string java = LCDR_SPY_JAVA;
  std::string lcm_jar = LCDR_SPY_LCM_JAR;
  std::string jchart2d_jar = LCDR_SPY_JCHART2D_JAR;
  std::string types_jar = projectJar("lcdr_lcmtypes.jar", LCDR_SPY_TYPES_JAR);
  std::string check_jar = projectJar("lcdr_spy_check.jar", LCDR_SPY_CHECK_JAR);
  std::vector<std::string> extra_jars;
  double check_seconds = 0.0;
  bool print_command = false;
  std::string max_heap = "256m";

  CLI::App app{"lcdr-spy: lcm-spy with the LCDR message types, on the deployment's LCM URL", kProgram};
  app.add_option("--lcm-url", lcm_url, "LCM URL (default: $LCM_DEFAULT_URL, else loopback ttl=0)");
  app.add_option("--java", java, "the java launcher")->capture_default_str();
  app.add_option("--types-jar", types_jar, "the LCDR types jar")->capture_default_str();
  app.add_option("--lcm-jar", lcm_jar, "LCM's Java library (lcm.spy.Spy)")->capture_default_str();
  app.add_option("--jchart2d-jar", jchart2d_jar, "jchart2d (lcm-spy's plots)")->capture_default_str();
  app.add_option("--jar", extra_jars, "another jar of LCM types for the class path (repeatable)");
  app.add_option("--check", check_seconds,
                 "no window: listen SECONDS, print each channel's type as lcm-spy resolves it; "
                 "exit 1 if a channel has no type or a message does not decode");
  app.add_option("--max-heap", max_heap, "java's -Xmx")->capture_default_str();
  app.add_flag("--print-command", print_command, "print the java command and exit");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : lcdr::cli::kExitUsage;
  }

  std::vector<std::string> command;
  try {
    const bool check = app.count("--check") > 0;
    if (check && (!std::isfinite(check_seconds) || check_seconds <= 0.0 || check_seconds > 86400.0)) {
      char got[64];
      std::snprintf(got, sizeof got, "%g", check_seconds);
      throw UsageError{std::string("--check must be a number of seconds in (0, 86400], got ") + got};
    }
    if (lcm_url.empty() && app.count("--lcm-url") > 0) throw UsageError{"--lcm-url must not be empty"};
    if (lcm_url.empty()) {
      const char* env = std::getenv("LCM_DEFAULT_URL");
      lcm_url = (env != nullptr && env[0] != '\0') ? env : lcdr::kDefaultLcmUrl;
    }
    requireUrl(lcm_url);
    if (java.empty() || !isExecutable(java)) {
      throw UsageError{"--java: '" + java + "' is not an executable (install default-jre-headless, or give --java)"};
    }
    if (max_heap.empty() || max_heap.find_first_not_of("0123456789kKmMgG") != std::string::npos ||
        max_heap.find_first_of("0123456789") != 0) {
      throw UsageError{"--max-heap: expected a size like 256m, got '" + max_heap + "'"};
    }
    requireJar("--lcm-jar", lcm_jar, "install liblcm-java, or give --lcm-jar");
    requireJar("--jchart2d-jar", jchart2d_jar, "install libjchart2d-java, or give --jchart2d-jar");
    requireJar("--types-jar", types_jar, "build the target lcdr_lcmtypes_java, or give --types-jar");
    for (const auto& jar : extra_jars) requireJar("--jar", jar, "give the path of an existing jar");
    if (check) requireJar("--check", check_jar, "build the target lcdr_spy_check_java");

    std::string class_path = lcm_jar + ":" + jchart2d_jar + ":" + types_jar;
    for (const auto& jar : extra_jars) class_path += ":" + jar;
    if (check) class_path += ":" + check_jar;

    // lcm-spy without a display dies with a HeadlessException deep in Swing: say it first.
    const char* display = std::getenv("DISPLAY");
    if (!check && !print_command && (display == nullptr || display[0] == '\0')) {
      throw UsageError{"no X display ($DISPLAY is not set): run it in a desktop session, over ssh -X, "
                       "or under xvfb-run; 'lcdr-spy --check SECONDS' needs no display"};
    }

    command = {java, "-Djava.net.preferIPv4Stack=true", "-Xmx" + max_heap, "-cp", class_path};
    if (check) {
      command.insert(command.end(), {"-Djava.awt.headless=true", "lcdrspy.SpyCheck", lcm_url});
      char seconds[64];
      std::snprintf(seconds, sizeof seconds, "%g", check_seconds);
      command.emplace_back(seconds);
    } else {
      command.insert(command.end(), {"lcm.spy.Spy", "--lcm-url=" + lcm_url});
    }
  } catch (const UsageError& e) {
    std::cerr << kProgram << ": " << e.message << "\n";
    return lcdr::cli::kExitUsage;
  }

  if (print_command) {
    std::string line;
    for (const auto& arg : command) line += (line.empty() ? "" : " ") + shellQuote(arg);
    std::cout << line << "\n";
    return 0;
  }
  std::vector<char*> c_args;
  for (auto& arg : command) c_args.push_back(arg.data());
  c_args.push_back(nullptr);
  ::execv(c_args[0], c_args.data());
  std::cerr << kProgram << ": cannot start " << command[0] << ": " << std::strerror(errno) << "\n";
  return lcdr::cli::kExitRuntime;
}
