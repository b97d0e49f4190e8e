// `smc report DIR`: a static HTML page with gnuplot plots and the tables behind them, from
// whatever stage outputs DIR holds: identifications (DIR/<name>/identification.yaml with
// DIR/<name>.json), tuning (DIR/tune.json and its checkpoints), the closed-loop comparison
// (DIR/compare.json, DIR/compare/*.csv) and the deployment (DIR/deploy.json with its log).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace smc::report {

struct ReportOptions {
  std::string title = "smc-toolkit report";  // page title
  int max_points = 1500;  // points per plotted series (longer series are decimated), >= 1
  std::function<void(const std::string&)> progress;  // told each section as it starts

  void validate() const;  // throws std::invalid_argument naming the field
};

struct ReportSummary {
  std::string index_path;             // the page written (OUT/index.html)
  int sections = 0;                   // sections in the page
  int plots = 0;                      // plots made (PNG files beside the page)
  std::vector<std::string> warnings;  // plots that could not be made, and why
  double wall_time_s = 0.0;           // [s]

  // "4 sections, 27 plots in 5.3 s: out/report/index.html"
  std::string brief() const;
};

// Writes the report of the stage outputs in `dir` to `out` (empty: dir/report). The plots are
// made in a staging folder beside `out` and moved in with the page last, so a failed or
// killed run leaves the previous report (or none), never a page without its plots. Throws
// InputError naming `dir` when it is not a directory or holds no stage output, and naming the
// file of a malformed summary or log; nothing is written then.
ReportSummary write_report(const std::string& dir, const std::string& out,
                           const ReportOptions& options = {});

}  // namespace smc::report
