#include "lcdr/model_cli/workspace_plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>
#include <vector>

#include "lcdr/model_cli/json_writer.h"
#include "lcdr/trajectory/circle.h"

extern char** environ;

namespace lcdr::model_cli {
namespace fs = std::filesystem;
namespace {

constexpr double kPi = 3.14159265358979323846;

// A private temporary directory, removed with everything in it on scope exit.
class TempDir {
 public:
  TempDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") +
                          "/lcdr-model-XXXXXX";
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (mkdtemp(buf.data()) == nullptr) {
      throw ComputationError("plot_failed", "cannot create a temporary directory from " +
                                                pattern + ": " + std::strerror(errno));
    }
    path_ = buf.data();
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// A gnuplot single-quoted string: no escapes except '' for a quote.
std::string gpQuote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}

// A gnuplot double-quoted string; a newline becomes gnuplot's \n.
std::string gpText(const std::string& s) {
  std::string q = "\"";
  for (const char c : s) {
    if (c == '\n') {
      q += "\\n";
      continue;
    }
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

void writeFile(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw ComputationError("plot_failed", "cannot write " + path.string());
}

bool isExecutableInPath(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) dir = ".";
    if (access((dir + "/" + name).c_str(), X_OK) == 0) return true;
  }
  return false;
}

std::string readFile(const fs::path& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Runs `gnuplot script` with stdin from /dev/null and stdout and stderr into `log`.
// Returns the exit status, or throws when gnuplot cannot be started.
int runGnuplot(const std::string& gnuplot, const fs::path& script, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  const std::string script_s = script.string();
  std::vector<char*> argv = {const_cast<char*>(gnuplot.c_str()), const_cast<char*>(script_s.c_str()),
                             nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, gnuplot.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw ComputationError("gnuplot_missing", "cannot run gnuplot (\"" + gnuplot + "\"): " +
                                                  std::strerror(rc) +
                                                  "; install gnuplot (Debian: apt-get install "
                                                  "gnuplot-nox) or leave out --png");
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw ComputationError("plot_failed", "waitpid on gnuplot failed");
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace

std::string gnuplotExecutable() {
  const char* env = std::getenv("LCDR_GNUPLOT");
  return (env != nullptr && *env != '\0') ? env : "gnuplot";
}

void plotWorkspace(const WorkspaceSlice& s, const std::string& png_path) {
  const std::string gnuplot = gnuplotExecutable();
  if (!isExecutableInPath(gnuplot)) {
    throw ComputationError("gnuplot_missing",
                           "--png needs gnuplot, but \"" + gnuplot +
                               "\" was not found in PATH; install gnuplot (Debian: apt-get "
                               "install gnuplot-nox), set LCDR_GNUPLOT, or leave out --png");
  }
  TempDir dir;
  const fs::path data = dir.path() / "feasible.dat";
  const fs::path circle_data = dir.path() / "circle.dat";
  const fs::path script = dir.path() / "plot.gp";
  const fs::path png = dir.path() / "plot.png";
  const fs::path log = dir.path() / "gnuplot.log";

  // Feasible points: x y capacity_margin tension_margin [m m N N].
  std::string d = "# x_m y_m capacity_margin_n tension_margin_n (feasible points only)\n";
  for (const GridPoint& g : s.points) {
    if (!g.f.feasible) continue;
    d += formatNumber(g.x_m) + ' ' + formatNumber(g.y_m) + ' ' +
         formatNumber(g.f.capacity_margin_n) + ' ' + formatNumber(g.f.tension_margin_n) + '\n';
  }
  writeFile(data, d);

  const trajectory::CircleTrajectory circle = trajectory::paperCircle();
  const Eigen::Vector3d& c = circle.centre_O();
  std::string cd = "# x_m y_m: the paper's circle\n";
  constexpr int kCirclePoints = 360;
  for (int i = 0; i <= kCirclePoints; ++i) {
    const double beta = 2.0 * kPi * i / kCirclePoints;
    cd += formatNumber(c.x() + circle.radius_m() * std::cos(beta)) + ' ' +
          formatNumber(c.y() + circle.radius_m() * std::sin(beta)) + '\n';
  }
  writeFile(circle_data, cd);

  const bool in_plane = std::abs(s.z_m - c.z()) <= kCircleSliceTolM;
  const std::string circle_title =
      in_plane ? "paper's circle (z = " + fixed(c.z(), 3) + " m)"
               : "paper's circle (reference only: it lies at z = " + fixed(c.z(), 3) + " m)";
  const double half = 0.5 * s.step_m;
  double cb_lo = s.min_capacity_margin_n.value_or(0.0);
  double cb_hi = s.max_capacity_margin_n.value_or(1.0);
  if (!(cb_hi > cb_lo)) cb_hi = cb_lo + 1.0;

  std::ostringstream gp;
  gp << "if (strstrt(GPVAL_TERMINALS.' ', ' pngcairo ') > 0) {\n"
     << "  set terminal pngcairo size 1000,900 noenhanced font 'Sans,11'\n"
     << "} else {\n"
     << "  set terminal png size 1000,900 noenhanced\n"
     << "}\n"
     << "set output " << gpQuote(png.string()) << "\n"
     << "set title " << gpText("LCDR tension-feasible region at rest, slice z = " + fixed(s.z_m, 4) +
                               " m\n" + std::to_string(s.feasible) + " of " +
                               std::to_string(s.points.size()) + " grid points feasible (step " +
                               shortestNumber(s.step_m) + " m, t in [" + shortestNumber(s.t_min_n) +
                               ", " + shortestNumber(s.t_max_n) + "] N); blank = infeasible")
     << "\n"
     << "set xlabel 'x [m]'\nset ylabel 'y [m]'\n"
     << "set cblabel 'capacity margin [N]: largest m with t in [t_min + m, t_max - m]'\n"
     << "set size ratio -1\n"
     << "set xrange [" << formatNumber(s.grid.x_min - half) << ":" << formatNumber(s.grid.x_max + half)
     << "]\n"
     << "set yrange [" << formatNumber(s.grid.y_min - half) << ":" << formatNumber(s.grid.y_max + half)
     << "]\n"
     << "set cbrange [" << formatNumber(cb_lo) << ":" << formatNumber(cb_hi) << "]\n"
     << "set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')\n"
     << "set style fill solid 1.0 noborder\n"
     << "set grid front lc rgb '#808080' lw 0.5\n"
     << "set key below\n"
     << "plot ";
  if (s.feasible > 0) {
    gp << gpQuote(data.string()) << " using 1:2:(" << formatNumber(half) << "):("
       << formatNumber(half) << "):3 with boxxyerror lc palette notitle, \\\n     ";
  }
  gp << gpQuote(circle_data.string()) << " using 1:2 with lines lw 2 lc rgb 'red' title "
     << gpText(circle_title) << "\n";
  writeFile(script, gp.str());

  const int status = runGnuplot(gnuplot, script, log);
  std::error_code ec;
  if (status != 0 || !fs::exists(png, ec) || fs::file_size(png, ec) == 0) {
    throw ComputationError("plot_failed", "gnuplot failed (exit status " + std::to_string(status) +
                                              "): " + readFile(log));
  }
  fs::copy_file(png, png_path, fs::copy_options::overwrite_existing, ec);
  if (ec) {
    throw ComputationError("plot_failed", "cannot write the PNG to " + png_path + ": " + ec.message());
  }
}

}  // namespace lcdr::model_cli
