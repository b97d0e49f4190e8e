#include <fmt/format.h>

#include "sections.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"

namespace smc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------ parse step
// What the section shows of `smc deploy --json` (a missing number reads NaN, shown "–").
struct DeployData {
  std::string stop_reason;           // why the runtime stopped
  double rms_error_rad = NAN;        // [rad] RMS tracking error
  double loop_period_p50_ms = NAN;   // [ms] median control period measured
  double loop_period_p99_ms = NAN;   // [ms] 99th percentile
  int periods = 0, overruns = 0;     // control periods run, and those that overran
  int timeouts = 0, crc_errors = 0;  // bus errors
  int goals_outside_limits = 0;      // goals clamped to the joint limits
  std::string log;                   // the deployment log (CSV), may be empty
};

DeployData parse_deploy(const json& s) {
  DeployData d;
  d.stop_reason = str(s, "stop_reason");
  d.rms_error_rad = num(s, "rms_error_rad");
  d.loop_period_p50_ms = num(s, "loop_period_p50_ms");
  d.loop_period_p99_ms = num(s, "loop_period_p99_ms");
  d.periods = s.value("periods", 0);
  d.overruns = s.value("overruns", 0);
  d.timeouts = s.value("timeouts", 0);
  d.crc_errors = s.value("crc_errors", 0);
  d.goals_outside_limits = s.value("goals_outside_limits", 0);
  d.log = str(s, "log");
  return d;
}

}  // namespace

std::string deploy_section(Stage& rep, const fs::path& dir) {
  const DeployData s = parse_deploy(read_json(dir / "deploy.json"));
  std::string h = html_table(
      {"stop", "RMS error [mrad]", "period p50 [ms]", "period p99 [ms]", "periods", "overruns",
       "time-outs", "CRC errors", "goals outside limits"},
      {{escape_html(s.stop_reason), fixed(1e3 * s.rms_error_rad, 2), fixed(s.loop_period_p50_ms, 3),
        fixed(s.loop_period_p99_ms, 3), fmt::format("{}", s.periods), fmt::format("{}", s.overruns),
        fmt::format("{}", s.timeouts), fmt::format("{}", s.crc_errors),
        fmt::format("{}", s.goals_outside_limits)}});
  fs::path log = s.log;
  if (log.empty() || !fs::exists(log)) log = dir / "deploy" / "deploy.csv";
  if (!fs::exists(log)) return h + "<p class=\"warn\">No deployment log.</p>\n";
  const CsvTable t = read_csv_file(log.string());
  const std::vector<std::string> joints = joints_of(t, "q.");
  std::vector<std::vector<double>> cols{column(t, "t")};
  for (const auto& j : joints) {
    cols.push_back(column(t, "q_cmd." + j));
    cols.push_back(column(t, "q." + j));
  }
  const std::string d = rep.data("deploy", cols);
  const int nj = static_cast<int>(joints.size());
  std::string b = fmt::format(
      "set multiplot layout {},1 title 'deployment over Protocol 2.0: "
      "goal written and position read'\n",
      nj);
  for (int j = 0; j < nj; ++j) {
    b += fmt::format("set ylabel '{} [rad]'\n", gnuplot_quote(joints[j]));
    b += j == nj - 1 ? "set xlabel 'time [s]'\n" : "unset xlabel\n";
    b += fmt::format(
        "plot '{0}' u 1:{1} w l lc rgb '#999999' t 'goal', '' u 1:{2} w l lw 1.3 "
        "lc rgb '#1f77b4' t 'position read'\n",
        gnuplot_quote(d), 2 + 2 * j, 3 + 2 * j);
  }
  b += "unset multiplot\n";
  h += rep.figure("deploy", b,
                  "The deployed controller on the bus: goal positions written and positions "
                  "read back, per joint (move to home, then the multi-sine).",
                  1000, 220 * nj + 60);
  return h;
}

}  // namespace smc::report
