#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <set>

#include "sections.h"
#include "smc/common/error.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"

namespace smc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------ parse step
// What the section shows of `smc identify --json` (a missing number reads NaN, shown "–").
struct ModelRow {
  std::string model;
  double train_mae_rad = NAN, holdout_mae_rad = NAN;  // [rad] free-rollout MAE
  double cost = NAN;                                  // ½Σr² [rad²]
  int iterations = 0;
  double fit_time_s = NAN;  // [s]
};
struct ParameterRow {
  std::string name, unit;
  double value = NAN, stddev = NAN;  // [unit]
};
struct StiffnessRow {
  double kp = NAN;                                         // raw Position P Gain
  double value_nm_per_rad = NAN, stddev_nm_per_rad = NAN;  // K_s (SPEC eq. 4)
};
struct ValueStddev {
  double value = NAN, stddev = NAN;
};
struct FrictionBoundRow {
  double coverage_achieved = NAN;  // fraction of samples under the bound
  double v0_nm = NAN, v1_nm_per_rad = NAN, v2_nm_s2_per_rad2 = NAN;  // SPEC eq. (2)
};
struct LogRow {
  std::string name, role;  // log file, "training" or "holdout"
  double mae_rad = NAN;    // [rad] free-rollout MAE
  double residual_lag1_autocorrelation = NAN;
};
struct IdentificationData {
  bool has_summary = false;  // DIR/<name>.json exists
  std::string model = "?";   // the chosen model
  std::string logs_hash = "?";
  std::optional<std::vector<ModelRow>> models;
  std::optional<std::vector<ParameterRow>> parameters;  // of the chosen model
  std::optional<std::vector<StiffnessRow>> stiffness;
  std::optional<ValueStddev> back_emf_damping_nm_s_per_rad;  // B_e = k_t²/R
  std::optional<FrictionBoundRow> friction_bound;
  std::optional<std::vector<LogRow>> per_log;
};

IdentificationData parse_identification(const json& s) {
  IdentificationData d;
  if (s.is_null()) return d;
  d.has_summary = true;
  d.model = str(s, "model", "?");
  d.logs_hash = str(s, "logs_hash", "?");
  if (s.contains("models")) {
    d.models.emplace();
    for (const auto& m : s["models"]) {
      d.models->push_back({str(m, "model"), num(m, "train_mae_rad"), num(m, "holdout_mae_rad"),
                           num(m, "cost"), m.value("iterations", 0), num(m, "fit_time_s")});
    }
  }
  if (s.contains("parameters")) {
    d.parameters.emplace();
    for (const auto& [pname, p] : s["parameters"].items())
      d.parameters->push_back({pname, str(p, "unit"), num(p, "value"), num(p, "stddev")});
  }
  if (s.contains("stiffness_nm_per_rad")) {
    d.stiffness.emplace();
    for (const auto& k : s["stiffness_nm_per_rad"])
      d.stiffness->push_back({num(k, "kp"), num(k, "value"), num(k, "stddev")});
  }
  if (s.contains("back_emf_damping_nm_s_per_rad")) {
    const auto& b = s["back_emf_damping_nm_s_per_rad"];
    d.back_emf_damping_nm_s_per_rad = ValueStddev{num(b, "value"), num(b, "stddev")};
  }
  if (s.contains("friction_bound")) {
    const auto& f = s["friction_bound"];
    d.friction_bound = FrictionBoundRow{num(f, "coverage_achieved"), num(f, "v0_nm"),
                                        num(f, "v1_nm_per_rad"), num(f, "v2_nm_s2_per_rad2")};
  }
  if (s.contains("per_log")) {
    d.per_log.emplace();
    for (const auto& l : s["per_log"]) {
      d.per_log->push_back({str(l, "name"), str(l, "role"), num(l, "mae_rad"),
                            num(l, "residual_lag1_autocorrelation")});
    }
  }
  return d;
}

// ------------------------------------------------------------------ tables

std::string summary_tables(const IdentificationData& s) {
  std::string h = fmt::format(
      "<p>Chosen model: <b>{}</b> (lowest held-out mean absolute error when held-out logs are "
      "given, else training). Logs hash {}.</p>\n",
      escape_html(s.model), escape_html(s.logs_hash));
  if (s.models) {
    std::vector<std::vector<std::string>> rows;
    for (const ModelRow& m : *s.models) {
      rows.push_back(
          {m.model == s.model ? "<b>" + escape_html(m.model) + "</b>" : escape_html(m.model),
           fixed(1e3 * m.train_mae_rad, 2), fixed(1e3 * m.holdout_mae_rad, 2), sig(m.cost),
           fmt::format("{}", m.iterations), fixed(m.fit_time_s, 2)});
    }
    h += html_table({"model", "train MAE [mrad]", "held-out MAE [mrad]", "cost ½Σr² [rad²]",
                     "iterations", "fit time [s]"},
                    rows);
  }
  if (s.parameters) {
    std::vector<std::vector<std::string>> rows;
    for (const ParameterRow& p : *s.parameters) {
      rows.push_back({escape_html(p.name), sig(p.value), sig(p.stddev), escape_html(p.unit),
                      p.value != 0.0 ? fixed(100.0 * p.stddev / std::abs(p.value), 1) : "–"});
    }
    h += "<p>Parameters of the chosen model, ± one standard deviation (Ceres covariance "
         "scaled by the residual variance):</p>\n";
    h += html_table({"parameter", "value", "± σ", "unit", "σ / |value| [%]"}, rows);
  }
  std::vector<std::vector<std::string>> derived;
  if (s.stiffness) {
    for (const StiffnessRow& k : *s.stiffness) {
      derived.push_back({fmt::format("stiffness K_s at kp {} (eq. 4)", k.kp),
                         sig(k.value_nm_per_rad), sig(k.stddev_nm_per_rad), "N·m/rad"});
    }
  }
  if (s.back_emf_damping_nm_s_per_rad) {
    const ValueStddev& b = *s.back_emf_damping_nm_s_per_rad;
    derived.push_back({"back-EMF damping B_e = k_t²/R", sig(b.value), sig(b.stddev), "N·m·s/rad"});
  }
  if (s.friction_bound) {
    const FrictionBoundRow& f = *s.friction_bound;
    derived.push_back({fmt::format("friction bound (eq. 2), covers {:.1f}% of samples",
                                   100.0 * f.coverage_achieved),
                       fmt::format("{} + {}|q| + {}q̇²", sig(f.v0_nm), sig(f.v1_nm_per_rad),
                                   sig(f.v2_nm_s2_per_rad2)),
                       "", "N·m"});
  }
  if (!derived.empty()) h += html_table({"derived", "value", "± σ", "unit"}, derived);
  if (s.per_log) {
    std::vector<std::vector<std::string>> rows;
    for (const LogRow& l : *s.per_log) {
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
  const IdentificationData s =
      parse_identification(fs::exists(summary_path) ? read_json(summary_path) : json());
  const std::string& chosen = s.model;
  std::string h = fmt::format("<h3 id=\"id-{0}\">{0}</h3>\n", escape_html(name));
  if (s.has_summary) h += summary_tables(s);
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
  if (s.per_log) {
    for (const LogRow& l : *s.per_log) {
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
        "plot '{0}' u 1:8:9 w filledcurves lc rgb '#f4b183' t '95% band of the parameter "
        "uncertainty', '' u 1:7 w l lc rgb '#1f77b4' t 'measured − model', "
        "'' u 1:($10 > 0 ? 0 : 1/0) w p pt 7 ps 0.3 lc rgb '#cc3333' t 'torque off'\n"
        "unset multiplot\n",
        gnuplot_quote(d), gnuplot_quote(stem), role, gnuplot_quote(chosen));
    h += rep.figure(
        "fit-" + name + "-" + stem, body,
        fmt::format("{} ({}): the {} model's free rollout against the measured position; the "
                    "band is the 95% spread of rollouts with parameters drawn from the fit's "
                    "covariance.",
                    stem, role, chosen),
        900, 560);
  }
  return h;
}

}  // namespace smc::report
