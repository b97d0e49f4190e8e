// `smc report DIR`: the HTML report of the stage outputs in DIR (smc/report/report.h).
#include <cstdio>

#include "commands.h"
#include "smc/report/report.h"

namespace smc::app {
namespace {

struct ReportArgs {
  std::string dir;
  std::string out;  // default DIR/report
  report::ReportOptions options;
  bool quiet = false;
};

int run_report(const ReportArgs& a) {
  report::ReportOptions options = a.options;
  if (!a.quiet) {
    options.progress = [](const std::string& what) {
      std::printf("report: %s\n", what.c_str());
      std::fflush(stdout);
    };
  }
  const report::ReportSummary s = report::write_report(a.dir, a.out, options);
  if (!a.quiet) {
    std::printf("report: %s\n", s.brief().c_str());
    for (const auto& w : s.warnings) std::fprintf(stderr, "smc report: warning: %s\n", w.c_str());
  }
  return s.warnings.empty() ? 0 : 3;
}

}  // namespace

Runner add_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* sub = app.add_subcommand(
      "report",
      "Write a static HTML report (no network needed) with gnuplot plots and the tables behind "
      "them from the stage outputs in DIR: identification fits with their uncertainty, tuning "
      "convergence, every controller's tracking, chattering, sliding variable and adaptive "
      "gain, the deployment. Exit 3 when a plot could not be made (the page says which).");
  sub->add_option("DIR", args->dir, "Output directory of the main job or of a stage")->required();
  output_dir(sub->add_option("--out", args->out, "Report directory (default DIR/report)"),
             args->out, {"index.html", "*.png"});
  sub->add_option("--title", args->options.title, "Page title")->capture_default_str();
  sub->add_option("--max-points", args->options.max_points, "Points per plotted series (decimated)")
      ->capture_default_str()
      ->check(CLI::Range(100, 1000000));
  sub->add_flag("--quiet", args->quiet, "Print nothing on success");
  return [args] { return run_report(*args); };
}

}  // namespace smc::app
