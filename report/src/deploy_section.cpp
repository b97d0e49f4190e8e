#include <fmt/format.h>

#include <cmath>

#include "sections.h"
#include "smc/common/error.h"
#include "smc/deploy/runtime.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"

namespace smc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------ parse step
// `smc deploy --json`, read back through the deploy library's own conversion.
deploy::DeploySummary parse_deploy(const fs::path& path) {
  const json j = read_json(path);
  try {
    return j.get<deploy::DeploySummary>();
  } catch (const json::exception& e) {
    throw InputError(path.string(), "", fmt::format("not a deploy summary ({})", e.what()));
  }
}

}  // namespace

std::string deploy_section(Stage& rep, const fs::path& dir) {
  const deploy::DeploySummary s = parse_deploy(dir / "deploy.json");
  std::string h = html_table(
      {"stop", "RMS error [mrad]", "period p50 [ms]", "period p99 [ms]", "periods", "overruns",
       "time-outs", "CRC errors", "goals outside limits"},
      {{escape_html(s.stop_message),
        (std::isfinite(s.rms_error_rad) ? fixed(1e3 * s.rms_error_rad, 2) : std::string("–")),
        fixed(s.period_p50_ms, 3), fixed(s.period_p99_ms, 3), fmt::format("{}", s.periods),
        fmt::format("{}", s.overruns), fmt::format("{}", s.timeouts),
        fmt::format("{}", s.crc_errors), fmt::format("{}", s.goals_outside_limits)}});
  fs::path log = s.log_path;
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
