// lcdr-model: the LCDR model as a command-line calculator (ik, fk, tensions, workspace).
// Argument plumbing only; the computations are in lcdr/model_cli/commands.h.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/model_cli/args.h"
#include "lcdr/model_cli/commands.h"
#include "lcdr/model_cli/json_writer.h"
#include "lcdr/model_cli/workspace_plot.h"

namespace {

constexpr int kExitComputation = 1;
constexpr int kExitUsage = 2;

constexpr const char* kFooter = R"(
Output: one JSON document on stdout; numbers printed with %.17g (they round-trip).
Exit codes:
  0  success (also for tensions with "status": "infeasible")
  1  the computation has no answer (e.g. fk with inconsistent lengths, a cable of zero
     length, gnuplot missing for --png): {"error": CODE, "message": TEXT} on stdout
     and the message on stderr
  2  bad arguments or a bad config file: a message on stderr, nothing on stdout
Lists are comma-separated, without blanks or quoted: --pos -0.1,0,-0.4 or --pos "-0.1, 0, -0.4".
NaN and infinities are rejected.)";

int printJson(const std::string& json) {
  std::fputs(json.c_str(), stdout);
  std::fputc('\n', stdout);
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::fputs("lcdr-model: error: cannot write to stdout\n", stderr);
    return kExitComputation;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = lcdr::model_cli;

  CLI::App app{"lcdr-model: inverse and forward kinematics, cable tensions and the\n"
               "tension-feasible workspace of the LCDR cable robot, from its config."};
  app.footer(kFooter);
  app.require_subcommand(1);
  app.fallthrough();   // --config may also follow the subcommand
  std::string config_path = LCDR_DEFAULT_CONFIG;
  app.add_option("--config", config_path, "robot configuration (YAML)")
      ->type_name("FILE")
      ->capture_default_str();

  std::string pos, acc = "0,0,0", force = "0,0,0", winch_lengths, near, max_residual, tmin, tmax;
  std::string z, step = "0.01", png;

  CLI::App* ik = app.add_subcommand("ik", "inverse kinematics (Eq. 3-9) at a platform position");
  ik->add_option("--pos", pos, "platform centre p_OM as X,Y,Z [m], in {O}")->type_name("X,Y,Z")->required();
  ik->footer("Prints {\"cable_lengths\": [9] m, \"winch_lengths\": [6] m, \"unit_vectors\": [[3] x 9]}\n"
             "(unit vectors E_k from the base anchor towards the platform).");

  CLI::App* fk = app.add_subcommand("fk", "forward kinematics (Eq. 10-11) from the winch lengths");
  fk->add_option("--winch-lengths", winch_lengths, "all winch lengths L1,...,L6 [m]")
      ->type_name("L1,...,L6")
      ->required();
  CLI::Option* near_opt =
      fk->add_option("--near", near, "previous estimate X,Y,Z [m]: pick the mirror solution nearer it "
                                     "(default: the lower one)")
          ->type_name("X,Y,Z");
  CLI::Option* max_residual_opt = fk->add_option(
      "--max-residual", max_residual,
      "largest accepted RMS winch-length residual [m] (default " +
          cli::shortestNumber(cli::kDefaultMaxResidualM) + ")")
      ->type_name("M");
  fk->footer("Prints {\"position\": [3] m, \"residual_rms\": m}; exit 1 (error \"fk_inconsistent\")\n"
             "when no position has these lengths or the residual exceeds --max-residual.");

  CLI::App* tensions = app.add_subcommand("tensions", "optimal cable tensions (Eq. 22) at a position");
  tensions->add_option("--pos", pos, "platform centre p_OM as X,Y,Z [m]")->type_name("X,Y,Z")->required();
  tensions->add_option("--acc", acc, "platform acceleration AX,AY,AZ [m/s^2]")
      ->type_name("AX,AY,AZ")
      ->capture_default_str();
  tensions->add_option("--force", force, "external force on the platform FX,FY,FZ [N]")
      ->type_name("FX,FY,FZ")
      ->capture_default_str();
  CLI::Option* t_tmin = tensions->add_option("--tmin", tmin, "minimum tension [N] (default: config)")->type_name("N");
  CLI::Option* t_tmax = tensions->add_option("--tmax", tmax, "maximum tension [N] (default: config)")->type_name("N");
  tensions->footer(
      "Wrench w = [m (acc - g) - force ; 0] (Eq. 16). Prints {\"status\": \"ok\"|\"infeasible\",\n"
      "\"tensions\": [9] N, \"winch_tensions\": [6] N, \"at_min\": [...], \"at_max\": [...],\n"
      "\"t_min\": N, \"t_max\": N}; at_min/at_max are 1-based cable numbers; when infeasible\n"
      "tensions, winch_tensions, at_min and at_max are null (exit code 0).");

  CLI::App* workspace =
      app.add_subcommand("workspace", "tension-feasible region at rest of a horizontal slice");
  workspace->add_option("--z", z, "height of the slice [m], inside the config's workspace box")
      ->type_name("Z")
      ->required();
  workspace->add_option("--step", step, "grid step in x and y [m]")->type_name("S")->capture_default_str();
  CLI::Option* w_tmin = workspace->add_option("--tmin", tmin, "minimum tension [N] (default: config)")->type_name("N");
  CLI::Option* w_tmax = workspace->add_option("--tmax", tmax, "maximum tension [N] (default: config)")->type_name("N");
  CLI::Option* png_opt = workspace->add_option("--png", png, "also plot the slice into this PNG (gnuplot)")
      ->type_name("FILE");
  workspace->footer(
      "Grid over limits.workspace_min_m/max_m in x and y; wrench at rest, requiredWrench(0).\n"
      "Prints the grid, counts, feasible fraction and bounding box, min_tension_margin (the\n"
      "smallest min(min t - t_min, t_max - max t) of the optimal tensions over feasible points),\n"
      "capacity_margin (min/max over feasible points of the largest m with a solution in\n"
      "[t_min + m, t_max - m]), the paper's circle check when |z + 0.4| <= 1 mm, and \"png\".");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);   // prints the help, or the error to stderr
    return code == 0 ? 0 : kExitUsage;
  }

  try {
    const lcdr::config::LcdrConfig config = lcdr::config::loadConfig(config_path);
    const lcdr::model::RobotModel model(config.robot);
    const double t_min_n = config.limits.t_min_n;
    const double t_max_n = config.limits.t_max_n;

    if (ik->parsed()) {
      const Eigen::Vector3d p_OM = cli::parseVector3(pos, "--pos");
      return printJson(cli::ikJson(cli::computeIk(model, p_OM)));
    }
    if (fk->parsed()) {
      const std::vector<double> l = cli::parseNumberList(
          winch_lengths, model.numWinches(), "--winch-lengths",
          "L1,...,L" + std::to_string(model.numWinches()));
      Eigen::Vector3d p_near;
      if (near_opt->count() > 0) p_near = cli::parseVector3(near, "--near");
      const double max_residual_m = max_residual_opt->count() > 0
                                        ? cli::parseNumber(max_residual, "--max-residual")
                                        : cli::kDefaultMaxResidualM;
      const Eigen::VectorXd lengths = Eigen::Map<const Eigen::VectorXd>(l.data(), static_cast<Eigen::Index>(l.size()));
      return printJson(cli::fkJson(cli::computeFk(model, lengths,
                                                  near_opt->count() > 0 ? &p_near : nullptr,
                                                  max_residual_m)));
    }
    if (tensions->parsed()) {
      const Eigen::Vector3d p_OM = cli::parseVector3(pos, "--pos");
      const Eigen::Vector3d a_OM = cli::parseVector3(acc, "--acc");
      const Eigen::Vector3d f_ext = cli::parseVector3(force, "--force");
      const double lo = t_tmin->count() > 0 ? cli::parseNumber(tmin, "--tmin") : t_min_n;
      const double hi = t_tmax->count() > 0 ? cli::parseNumber(tmax, "--tmax") : t_max_n;
      return printJson(cli::tensionsJson(cli::computeTensions(model, p_OM, a_OM, f_ext, lo, hi)));
    }
    if (workspace->parsed()) {
      cli::WorkspaceRequest request;
      request.z_m = cli::parseNumber(z, "--z");
      request.step_m = cli::parseNumber(step, "--step");
      request.t_min_n = w_tmin->count() > 0 ? cli::parseNumber(tmin, "--tmin") : t_min_n;
      request.t_max_n = w_tmax->count() > 0 ? cli::parseNumber(tmax, "--tmax") : t_max_n;
      const cli::WorkspaceSlice slice = cli::computeWorkspace(model, config.limits, request);
      if (png_opt->count() > 0) {
        cli::plotWorkspace(slice, png);
        return printJson(cli::workspaceJson(slice, &png));
      }
      return printJson(cli::workspaceJson(slice));
    }
    return kExitUsage;   // unreachable: require_subcommand(1)
  } catch (const lcdr::config::ConfigError& e) {
    std::fprintf(stderr, "lcdr-model: config error: %s\n", e.what());
    return kExitUsage;
  } catch (const cli::ArgumentError& e) {
    std::fprintf(stderr, "lcdr-model: error: %s\nRun with --help for more information.\n", e.what());
    return kExitUsage;
  } catch (const cli::ComputationError& e) {
    std::fprintf(stderr, "lcdr-model: error: %s\n", e.what());
    printJson(cli::errorJson(e.code(), e.what()));
    return kExitComputation;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcdr-model: internal error: %s\n", e.what());
    printJson(cli::errorJson("internal", e.what()));
    return kExitComputation;
  }
}
