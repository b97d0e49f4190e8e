// PNG plots through gnuplot (Debian's gnuplot-nox): running a script with an atomic output,
// the closed-loop plot of `smc simulate --plot` (tracking, error, sliding variable and
// adaptive gain, one column of panels per joint), the tuner's convergence plot and the fit
// trace of `smc identify`.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "smc/control/closed_loop.h"

namespace smc::report {

// The scratch directories of the plots and reports ("smc-gnuplot-PID-N", "smc-plot-PID",
// "smc-report-PID" in the temporary directory) that killed runs left, once they are this old,
// are removed by the next run's first plot (smc::remove_stale_scratch); likewise a report's
// staging directory beside its output.
inline constexpr std::chrono::seconds kStaleScratchAge{600};
void remove_stale_plot_scratch();

// True when gnuplot is on the PATH.
bool have_gnuplot();

// A string for a gnuplot single-quoted literal: every quote doubled.
std::string gnuplot_quote(const std::string& text);

// Runs a gnuplot script whose terminal output is `tmp_output` (the script must `set output` to
// it), then renames that file to `output` (atomic). Returns false with `error` set (gnuplot's
// own message) when gnuplot is missing or fails.
bool run_gnuplot(const std::string& script, const std::string& tmp_output,
                 const std::string& output, std::string& error);

// Writes the plot atomically to `png_path`. Returns false with `error` set when gnuplot is
// missing or fails (the caller reports it; the run's other outputs are still written).
bool plot_closed_loop(const control::ClosedLoopResult& result, const std::string& png_path,
                      std::string& error);

// The best cost after each evaluation (`best_cost_history`, one value per evaluation; log
// scale) written atomically to `png_path` with `title`. Best effort: without gnuplot, or
// when it fails, nothing is written and nothing is reported (the tuning result stands).
void plot_convergence(const std::vector<double>& best_cost_history, const std::string& png_path,
                      const std::string& title);

// The plot of a fit trace (identify::format_fit_trace, OUT/<log>.fit.csv): goal, measured,
// the model's free rollout with its band, and where torque was off. Written atomically to
// `png_path`; returns false with `error` set when gnuplot is missing or fails.
bool plot_fit_trace(const std::string& csv_path, const std::string& png_path,
                    const std::string& title, std::string& error);

}  // namespace smc::report
