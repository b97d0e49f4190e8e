// PNG plots through gnuplot (Debian's gnuplot-nox): tracking, error, goal, sliding variable
// and adaptive gain of a closed-loop run, one column of panels per joint.
#pragma once

#include <string>

#include "smc/control/closed_loop.h"

namespace smc::app {

// True when gnuplot is on the PATH.
bool have_gnuplot();

// Runs a gnuplot script whose terminal output is `tmp_output` (the script must `set output` to
// it), then renames that file to `output` (atomic). Returns false with `error` set (gnuplot's
// own message) when gnuplot is missing or fails.
bool run_gnuplot(const std::string& script, const std::string& tmp_output,
                 const std::string& output, std::string& error);

// Writes the plot atomically to `png_path`. Returns false with `error` set when gnuplot is
// missing or fails (the caller reports it; the run's other outputs are still written).
bool plot_closed_loop(const control::ClosedLoopResult& result, const std::string& png_path,
                      std::string& error);

// The plot of a fit trace (identify::format_fit_trace, OUT/<log>.fit.csv): goal, measured,
// the model's free rollout with its band, and where torque was off. Written atomically to
// `png_path`; returns false with `error` set when gnuplot is missing or fails.
bool plot_fit_trace(const std::string& csv_path, const std::string& png_path,
                    const std::string& title, std::string& error);

}  // namespace smc::app
