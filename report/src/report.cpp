#include "smc/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "sections.h"
#include "smc/common/error.h"
#include "smc/report/html.h"
#include "stage.h"

namespace smc::report {

namespace fs = std::filesystem;

void ReportOptions::validate() const {
  if (max_points < 1)
    throw std::invalid_argument(
        fmt::format("ReportOptions.max_points = {}, expected >= 1", max_points));
}

std::string ReportSummary::brief() const {
  return fmt::format("{} sections, {} plots in {:.1f} s: {}", sections, plots, wall_time_s,
                     index_path);
}

ReportSummary write_report(const std::string& dir_name, const std::string& out_name,
                           const ReportOptions& options) {
  options.validate();
  const fs::path dir = dir_name;
  if (!fs::is_directory(dir)) {
    throw InputError(dir_name, "",
                     "not a directory (give the output directory of the main job "
                     "or of a stage)");
  }
  const fs::path out = out_name.empty() ? dir / "report" : fs::path(out_name);
  const auto t0 = std::chrono::steady_clock::now();
  Stage rep(out, options.max_points);
  std::vector<HtmlSection> sections;
  auto progress = [&](const std::string& what) {
    if (options.progress) options.progress(what);
  };
  // Identifications: every subdirectory with an identification.yaml.
  std::vector<fs::path> ids;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && fs::exists(e.path() / "identification.yaml")) ids.push_back(e.path());
  }
  std::sort(ids.begin(), ids.end());
  if (!ids.empty()) {
    std::string h =
        "<p>Output-error fits of the servo models (SPEC §5) to recorded logs: each model "
        "runs freely from the first sample of a log and is compared with the measured "
        "position.</p>\n";
    for (const auto& p : ids) {
      progress("identification " + p.filename().string());
      h += identification_section(rep, p, p.filename().string());
    }
    sections.push_back({"identification", "Identification", h});
  }
  if (fs::exists(dir / "tune.json")) {
    progress("tuning");
    sections.push_back({"tuning", "Tuning", tuning_section(rep, dir)});
  }
  if (fs::exists(dir / "compare.json")) {
    progress("closed loop");
    sections.push_back(
        {"closed-loop", "Every controller on a held-out scenario", compare_section(rep, dir)});
  }
  if (fs::exists(dir / "deploy.json")) {
    progress("deployment");
    sections.push_back({"deployment", "Deployment (virtual bus)", deploy_section(rep, dir)});
  }
  if (sections.empty()) {
    throw InputError(dir_name, "",
                     "no stage output found (expected <name>/identification.yaml, tune.json, "
                     "compare.json or deploy.json)");
  }
  const std::time_t now = std::time(nullptr);
  char when[64];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const PageInfo info{options.title, fs::absolute(dir).lexically_normal().string(), when,
                      rep.plots};
  rep.publish(html_page(info, sections, rep.warnings));
  ReportSummary summary;
  summary.index_path = (out / "index.html").string();
  summary.sections = static_cast<int>(sections.size());
  summary.plots = rep.plots;
  summary.warnings = rep.warnings;
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace smc::report
