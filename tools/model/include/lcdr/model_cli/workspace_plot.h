// PNG plot of a workspace slice, drawn by gnuplot run as a child process.
//
// The plot is an x-y map of the slice: each feasible grid point is a filled square of
// the grid step coloured by its capacity margin (commands.h: the largest m for which the
// point stays feasible with tensions in [t_min + m, t_max - m]); infeasible points are
// left blank. The paper's circle (centre (-0.1, 0, -0.4) m, radius 0.1 m) is overlaid:
// in its own plane when the slice is within kCircleSliceTolM of z = -0.4, else as a
// reference, labelled so. Axes in metres, the title gives z.
//
// gnuplot reads a data file and a script written to a private temporary directory
// ($TMPDIR or /tmp), writes the PNG there, and the file is then copied to `png_path`;
// the directory is removed afterwards. The terminal is pngcairo if this gnuplot has it,
// else png.
#pragma once

#include <string>

#include "lcdr/model_cli/commands.h"

namespace lcdr::model_cli {

/// Name or path of the gnuplot executable: $LCDR_GNUPLOT if set, else "gnuplot"
/// (looked up in PATH).
std::string gnuplotExecutable();

/// Writes the plot of `slice` to `png_path`. Throws ComputationError with code
/// "gnuplot_missing" when gnuplot cannot be found or started, "plot_failed" when it
/// fails (its error output is in the message) or the PNG cannot be written.
void plotWorkspace(const WorkspaceSlice& slice, const std::string& png_path);

}  // namespace lcdr::model_cli
