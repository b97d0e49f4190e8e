#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <set>

#include "sections.h"
#include "smc/common/error.h"
#include "smc/identify/identify_summary.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"

namespace smc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------ parse step
// `smc identify --json`, read back through the identify library's own conversion (a summary
// that is absent leaves the section with its figures only).
std::optional<identify::IdentifySummary> parse_identification(const fs::path& path) {
  if (!fs::exists(path)) return std::nullopt;
  const json j = read_json(path);
  try {
    return j.get<identify::IdentifySummary>();
  } catch (const json::exception& e) {
    throw InputError(path.string(), "", fmt::format("not an identify summary ({})", e.what()));
  }
}

// ------------------------------------------------------------------ tables

std::string summary_tables(const identify::IdentifySummary& s) {
  const std::string& chosen = s.chosen.label.empty() ? s.chosen.model : s.chosen.label;
  const bool cv = s.chosen.cv_scheme != "none";
  std::string h = fmt::format(
      "<p>Chosen: <b>{}</b> ({}). The held-out logs are scored once, with the chosen fit "
      "only. Logs hash {}.</p>\n",
      escape_html(chosen),
      cv ? "lowest " + escape_html(s.chosen.cv_scheme) + " cross-validated MAE on the training logs"
         : std::string("lowest training MAE: a single training log, no cross-validation"),
      escape_html(s.logs_hash));
  if (!s.models.empty()) {
    std::vector<std::vector<std::string>> rows;
    for (const identify::ModelFitSummary& m : s.models) {
      const std::string name = m.label.empty() ? m.model : m.label;
      rows.push_back({name == chosen ? "<b>" + escape_html(name) + "</b>" : escape_html(name),
                      fixed(1e3 * m.train_mae_rad, 2),
                      m.cv_scheme != "none" ? fixed(1e3 * m.cv_mae_rad, 2) : "–",
                      m.scored_holdout ? fixed(1e3 * m.holdout_mae_rad, 2) : "–", sig(m.cost),
                      fmt::format("{}", m.iterations), fixed(m.fit_time_s, 2)});
    }
    h += html_table({"candidate", "train MAE [mrad]", "CV MAE [mrad]", "held-out MAE [mrad]",
                     "cost ½Σr² [rad²]", "iterations", "fit time [s]"},
                    rows);
  }
  if (!s.chosen.parameters.empty()) {
    std::vector<std::vector<std::string>> rows;
    for (const identify::Estimate& p : s.chosen.parameters) {
      if (!p.at_bound.empty()) {
        rows.push_back({escape_html(p.name), sig(p.value),
                        "at " + escape_html(p.at_bound) + " bound", escape_html(p.unit), "–"});
        continue;
      }
      rows.push_back({escape_html(p.name), sig(p.value), sig(p.stddev), escape_html(p.unit),
                      p.value != 0.0 ? fixed(100.0 * p.stddev / std::abs(p.value), 1) : "–"});
    }
    h += "<p>Parameters of the chosen model, ± one standard deviation (Ceres covariance "
         "scaled by the residual variance and by the residuals' correlation time):</p>\n";
    h += html_table({"parameter", "value", "± σ", "unit", "σ / |value| [%]"}, rows);
  }
  std::vector<std::vector<std::string>> derived;
  for (const identify::StiffnessEntry& k : s.stiffness_nm_per_rad) {
    derived.push_back({fmt::format("stiffness K_s at kp {} (eq. 4)", k.kp), sig(k.value_nm_per_rad),
                       sig(k.stddev_nm_per_rad), "N·m/rad"});
  }
  if (const auto& b = s.back_emf_damping_nm_s_per_rad) {
    derived.push_back(
        {"back-EMF damping B_e = k_t²/R", sig(b->value), sig(b->stddev), "N·m·s/rad"});
  }
  if (const auto& f = s.friction_bound) {
    derived.push_back({fmt::format("friction bound (eq. 2), covers {:.1f}% of samples",
                                   100.0 * f->coverage_achieved),
                       fmt::format("{} + {}|q| + {}q̇²", sig(f->v0_nm), sig(f->v1_nm_per_rad),
                                   sig(f->v2_nm_s2_per_rad2)),
                       "", "N·m"});
  }
  if (!derived.empty()) h += html_table({"derived", "value", "± σ", "unit"}, derived);
  if (!s.chosen.per_log.empty()) {
    std::vector<std::vector<std::string>> rows;
    for (const identify::ScoredLog& l : s.chosen.per_log) {
      rows.push_back({escape_html(fs::path(l.name).filename().string()), escape_html(l.role),
                      fixed(1e3 * l.mae_rad, 2), fixed(l.residual_lag1_autocorrelation, 3)});
    }
    h += html_table({"log", "role", "free-rollout MAE [mrad]", "residual lag-1 autocorrelation"},
                    rows);
  }
  return h;
}

}  // namespace

std::string identification_section(Stage& rep, const fs::path& dir, const std::string& name) {
  const fs::path summary_path = dir.parent_path() / (name + ".json");
  const std::optional<identify::IdentifySummary> s = parse_identification(summary_path);
  const std::string chosen = s ? s->chosen.model : "?";
  std::string h = fmt::format("<h3 id=\"id-{0}\">{0}</h3>\n", escape_html(name));
  if (s) h += summary_tables(*s);
  // One figure per log: position with the model's 95% band, and the error with the band.
  std::vector<fs::path> fits;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    if (f.size() > 8 && f.substr(f.size() - 8) == ".fit.csv") fits.push_back(e.path());
  }
  std::sort(fits.begin(), fits.end());
  if (fits.empty()) {
    h += "<p class=\"warn\">No per-log fit data (*.fit.csv) in " + escape_html(dir.string()) +
         ".</p>\n";
  }
  std::set<std::string> holdout;
  if (s) {
    for (const identify::ScoredLog& l : s->chosen.per_log) {
      if (l.role == "holdout") holdout.insert(fs::path(l.name).stem().string());
    }
  }
  for (const fs::path& f : fits) {
    const CsvTable t = read_csv_file(f.string());
    const std::string stem = f.filename().string().substr(0, f.filename().string().size() - 8);
    const auto tt = column(t, "t_s"), goal = column(t, "goal_rad"),
               meas = column(t, "measured_rad"), model = column(t, "model_rad"),
               lo = column(t, "band_lower_rad"), hi = column(t, "band_upper_rad"),
               on = column(t, "torque_on");
    if (tt.empty() || model.empty() || lo.empty()) {
      throw InputError(f.string(), 1, "header", "expected t_s, model_rad, band_lower_rad ...");
    }
    std::vector<double> err(tt.size()), elo(tt.size()), ehi(tt.size()), off(tt.size());
    for (size_t k = 0; k < tt.size(); ++k) {
      err[k] = 1e3 * (meas[k] - model[k]);
      elo[k] = 1e3 * (lo[k] - model[k]);
      ehi[k] = 1e3 * (hi[k] - model[k]);
      off[k] = on[k] < 0.5 ? 1.0 : 0.0;
    }
    const std::string d =
        rep.data("fit-" + name + "-" + stem, {tt, goal, meas, model, lo, hi, err, elo, ehi, off});
    const std::string role = holdout.count(stem) ? "held out" : "training";
    const std::string body = fmt::format(
        "set multiplot layout 2,1 title '{1} ({2}): measured vs {3} model'\n"
        "set ylabel 'position [rad]'\nunset xlabel\n"
        "plot '{0}' u 1:5:6 w filledcurves lc rgb '#f4b183' t 'model, 95% band', "
        "'' u 1:2 w l lc rgb '#999999' t 'goal', '' u 1:3 w l lw 1.5 lc rgb '#1f77b4' "
        "t 'measured', '' u 1:4 w l lw 1.2 lc rgb '#d62728' t 'model (free rollout)'\n"
        "set ylabel 'measured − model [mrad]'\nset xlabel 'time [s]'\n"
        "plot '{0}' u 1:8:9 w filledcurves lc rgb '#f4b183' t '95% band (parameters and "
        "model error)', '' u 1:7 w l lc rgb '#1f77b4' t 'measured − model', "
        "'' u 1:($10 > 0 ? 0 : 1/0) w p pt 7 ps 0.3 lc rgb '#cc3333' t 'torque off'\n"
        "unset multiplot\n",
        gnuplot_quote(d), gnuplot_quote(stem), role, gnuplot_quote(chosen));
    h += rep.figure(
        "fit-" + name + "-" + stem, body,
        fmt::format("{} ({}): the {} model's free rollout against the measured position; the "
                    "band is the 95% spread of rollouts with parameters drawn from the fit's "
                    "covariance, widened by the model error measured in cross-validation.",
                    stem, role, chosen),
        900, 560);
  }
  return h;
}

}  // namespace smc::report
