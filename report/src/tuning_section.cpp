#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "sections.h"
#include "smc/common/error.h"
#include "smc/common/strict_json.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"
#include "smc/tune/batch_summary.h"

namespace smc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------ parse step
// `smc tune --json`, read back through the tune library's own conversion.
tune::BatchSummary parse_tuning(const fs::path& path) {
  const json j = read_json(path);
  try {
    return j.get<tune::BatchSummary>();
  } catch (const json::exception& e) {
    throw InputError(path.string(), "", fmt::format("not a tune summary ({})", e.what()));
  }
}

// The cost of every evaluation in the order the tuner ran them, from a checkpoint (JSON
// lines; see tune/tuner.h).
std::vector<double> checkpoint_costs(const fs::path& path) {
  std::ifstream in(path);
  std::vector<double> cost;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    json e;
    try {
      e = parse_json_strict(line, path.string());
    } catch (const InputError& err) {
      throw InputError(path.string(), lineno, "", std::string("not a JSON line: ") + err.what());
    }
    cost.push_back(num(e, "cost"));
  }
  return cost;
}

// The newest checkpoint of job `name` in `tune_dir` (empty path when there is none).
fs::path checkpoint_of(const fs::path& tune_dir, const std::string& name) {
  std::vector<fs::path> cps;
  if (fs::exists(tune_dir)) {
    for (const auto& e : fs::directory_iterator(tune_dir)) {
      const std::string f = e.path().filename().string();
      if (f.rfind(name + ".", 0) == 0 && f.find(".checkpoint.jsonl") != std::string::npos)
        cps.push_back(e.path());
    }
  }
  if (cps.empty()) return {};
  std::sort(cps.begin(), cps.end());
  return cps.back();
}

}  // namespace

std::string tuning_section(Stage& rep, const fs::path& dir) {
  const tune::BatchSummary s = parse_tuning(dir / "tune.json");
  std::string h;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> names;
  std::vector<double> rms_default, rms_tuned, rms_kin;
  for (const tune::JobSummary& j : s.jobs) {
    names.push_back(j.name);
    rms_default.push_back(1e3 * j.holdout_default_rms_error_rad);
    rms_tuned.push_back(1e3 * j.holdout_tuned_rms_error_rad);
    rms_kin.push_back(1e3 * j.holdout_kinematic_rms_error_rad);
    const double d = j.holdout_default_cost, t = j.holdout_tuned_cost;
    rows.push_back({escape_html(j.name), escape_html(j.controller),
                    sig(j.default_cost) + " → " + sig(j.tuned_cost),
                    sig(d) + " → " + sig(t) + fmt::format(" ({:+.0f}%)", 100.0 * (t / d - 1.0)),
                    fixed(rms_default.back(), 2) + " → " + fixed(rms_tuned.back(), 2),
                    fixed(rms_kin.back(), 2),
                    std::isfinite(j.ood_tuned_rms_error_rad)
                        ? fixed(1e3 * j.ood_default_rms_error_rad, 2) + " → " +
                              fixed(1e3 * j.ood_tuned_rms_error_rad, 2) + " (" +
                              fixed(1e3 * j.ood_kinematic_rms_error_rad, 2) + ")"
                        : std::string("–"),
                    fmt::format("{}", j.evaluations), fixed(j.wall_time_s, 1),
                    escape_html(j.termination)});
  }
  h += "<p>Costs are the batch's weighted sum (SPEC §6) over its training scenarios; the "
       "held-out columns score the same gains on scenarios the optimiser never saw, drawn from "
       "the training distribution; the out-of-distribution column on scenarios outside every "
       "training range (payload, latency, friction, noise) with another class of trajectory.</p>\n";
  h += html_table(
      {"job", "controller", "training cost, default → tuned", "held-out cost, default → tuned",
       "held-out RMS error [mrad], default → tuned", "kinematic control, held-out RMS [mrad]",
       "out-of-distribution RMS [mrad], default → tuned (kinematic)", "evaluations",
       "wall time [s]", "termination"},
      rows);
  // Convergence: best cost so far against the evaluation, per job, from the checkpoints.
  std::string plot_cmd;
  int series = 0;
  for (const std::string& name : names) {
    const fs::path cp = checkpoint_of(dir / "tune", name);
    if (cp.empty()) continue;
    const std::vector<double> cost = checkpoint_costs(cp);
    std::vector<double> idx, best;
    double b = INFINITY;
    for (const double c : cost) {
      idx.push_back(static_cast<double>(idx.size()));
      if (std::isfinite(c)) b = std::min(b, c);
      best.push_back(b);
    }
    const std::string d = rep.data("convergence-" + name, {idx, cost, best});
    plot_cmd += fmt::format(
        "{}'{}' u 1:2 w p pt 7 ps 0.35 lc {} notitle, '' u 1:3 w steps lw 2 "
        "lc {} t '{}'",
        series ? ", " : "plot ", gnuplot_quote(d), series + 1, series + 1, gnuplot_quote(name));
    ++series;
  }
  if (series > 0) {
    h += rep.figure("tune-convergence",
                    "set logscale y\nset xlabel 'evaluation'\nset ylabel 'cost (training "
                    "scenarios)'\nset title 'tuning convergence: every evaluation (points) and "
                    "the best so far (line)'\n" +
                        plot_cmd + "\n",
                    "Tuning convergence per job: the cost of each evaluation in the order the "
                    "optimisers ran them (default gains first, then the global, then the local "
                    "stage) and the best so far.",
                    900, 420);
  } else {
    h += "<p class=\"warn\">No checkpoints (tune/*.checkpoint.jsonl): no convergence plot.</p>\n";
  }
  if (!names.empty()) {
    std::vector<double> x;
    for (size_t i = 0; i < names.size(); ++i) x.push_back(static_cast<double>(i));
    const std::string d = rep.data("holdout", {x, rms_kin, rms_default, rms_tuned});
    std::string xtics;
    for (size_t i = 0; i < names.size(); ++i)
      xtics += fmt::format("{}'{}' {}", i ? ", " : "", gnuplot_quote(names[i]), i);
    h += rep.figure(
        "tune-holdout",
        fmt::format("set style data histogram\nset style histogram cluster gap 1\n"
                    "set style fill solid 0.8 border -1\nset boxwidth 0.9\nset logscale y\n"
                    "set ylabel 'held-out RMS error [mrad]'\nset xtics ({})\nset yrange [*:*]\n"
                    "plot '{}' u 2 t 'kinematic control' lc rgb '#999999', '' u 3 t 'default "
                    "gains' lc rgb '#1f77b4', '' u 4 t 'tuned gains' lc rgb '#2ca02c'\n",
                    xtics, gnuplot_quote(d)),
        "Held-out tracking error of every tuned controller, against its default gains and "
        "kinematic control on the same held-out scenarios (log scale).",
        900, 380);
  }
  return h;
}

}  // namespace smc::report
