// `smc report DIR`: a static HTML page (no network, no scripts needed to read it) with gnuplot
// plots and the tables behind them, from whatever stage outputs DIR holds: identifications
// (DIR/<name>/identification.yaml with DIR/<name>.json), tuning (DIR/tune.json and its
// checkpoints), the closed-loop comparison (DIR/compare.json, DIR/compare/*.csv) and the
// deployment (DIR/deploy.json with its log). The main job writes DIR/report/index.html.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "commands.h"
#include "plot.h"
#include "smc/common/atomic_file.h"
#include "smc/common/csv.h"
#include "smc/common/error.h"

namespace smc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ReportArgs {
  std::string dir;
  std::string out;  // default DIR/report
  std::string title = "smc-toolkit report";
  int max_points = 1500;  // per plotted series (the data are decimated to this)
  bool quiet = false;
};

std::string esc(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// gnuplot single-quoted strings: a quote is doubled.
std::string gq(const std::string& s) {
  std::string o;
  for (const char c : s) {
    o += c;
    if (c == '\'') o += '\'';
  }
  return o;
}

json read_json(const fs::path& p) {
  const std::string text = read_file(p.string());
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(p.string(), "", fmt::format("not valid JSON ({})", e.what()));
  }
}

double num(const json& j, const char* key, double fallback = NAN) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

std::string str(const json& j, const char* key, const std::string& fallback = "") {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : fallback;
}

std::string fixed(double v, int digits) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "–";
}

std::string sig(double v) {
  return std::isfinite(v) ? fmt::format("{:.4g}", v) : "–";
}

// An HTML table from a header and rows of cells (already escaped or plain numbers).
std::string table(const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows) {
  std::string h = "<table><thead><tr>";
  for (const auto& c : header) h += "<th>" + c + "</th>";
  h += "</tr></thead><tbody>\n";
  for (const auto& r : rows) {
    h += "<tr>";
    for (const auto& c : r) h += "<td>" + c + "</td>";
    h += "</tr>\n";
  }
  return h + "</tbody></table>\n";
}

class Report {
 public:
  // Plots are made in a staging folder next to `out` and moved in by publish(), the page
  // last: a failed or killed run leaves the previous report (or none), never a page without
  // its plots.
  Report(fs::path out, int max_points) : final_(std::move(out)), max_points_(max_points) {
    work_ = fs::temp_directory_path() / fmt::format("smc-report-{}", ::getpid());
    out_ = final_.parent_path() / fmt::format(".{}.tmp-{}", final_.filename().string(), ::getpid());
    fs::create_directories(work_);
    fs::create_directories(out_);
  }
  ~Report() {
    std::error_code ec;
    fs::remove_all(work_, ec);
    fs::remove_all(out_, ec);
  }
  void publish(const std::string& index_html) {
    fs::create_directories(final_);
    for (const auto& e : fs::directory_iterator(out_)) {
      fs::rename(e.path(), final_ / e.path().filename());
    }
    write_file_atomic((final_ / "index.html").string(), index_html);
  }
  Report(const Report&) = delete;
  Report& operator=(const Report&) = delete;

  // Space-separated data file of columns (decimated to max_points rows), for gnuplot.
  std::string data(const std::string& name, const std::vector<std::vector<double>>& columns) {
    const fs::path p = work_ / (name + ".dat");
    std::ofstream f(p);
    const size_t rows = columns.empty() ? 0 : columns[0].size();
    const size_t stride = std::max<size_t>(1, rows / static_cast<size_t>(max_points_));
    for (size_t k = 0; k < rows; k += stride) {
      for (size_t c = 0; c < columns.size(); ++c) {
        const double v = columns[c][k];
        f << (c ? " " : "");
        if (std::isfinite(v))
          f << v;
        else
          f << "NaN";
      }
      f << '\n';
    }
    return p.string();
  }

  // Runs `body` (gnuplot commands after the terminal and output) into OUT/<name>.png and
  // returns the figure's HTML (or a note saying why there is no plot).
  std::string figure(const std::string& name, const std::string& body, const std::string& caption,
                     int width, int height) {
    const std::string png = (out_ / (name + ".png")).string();
    const std::string tmp = png + ".tmp";
    const std::string script = fmt::format(
        "set terminal pngcairo noenhanced size {},{} font 'sans,9'\nset output '{}'\n"
        "set grid\nset key top right font 'sans,8'\n{}",
        width, height, gq(tmp), body);
    std::string error;
    if (!run_gnuplot(script, tmp, png, error)) {
      warnings.push_back(name + ": " + error);
      return "<p class=\"warn\">No plot " + esc(name) + ": " + esc(error) + "</p>\n";
    }
    ++plots;
    return fmt::format(
        "<figure><img src=\"{0}.png\" alt=\"{1}\" width=\"{2}\" height=\"{3}\">"
        "<figcaption>{1}</figcaption></figure>\n",
        esc(name), esc(caption), width, height);
  }

  int plots = 0;
  std::vector<std::string> warnings;

 private:
  fs::path final_, out_, work_;
  int max_points_;
};

std::vector<double> column(const CsvTable& t, const std::string& name) {
  const int c = t.column_index(name);
  std::vector<double> v;
  if (c < 0) return v;
  v.reserve(t.rows.size());
  for (const auto& r : t.rows) v.push_back(r[static_cast<size_t>(c)]);
  return v;
}

// Joint names of a SPEC §7-style table: the suffixes of `prefix.<joint>` columns.
std::vector<std::string> joints_of(const CsvTable& t, const std::string& prefix) {
  std::vector<std::string> j;
  for (const auto& c : t.columns)
    if (c.rfind(prefix, 0) == 0) j.push_back(c.substr(prefix.size()));
  return j;
}

// ------------------------------------------------------------------ identification

std::string identification_section(Report& rep, const fs::path& dir, const std::string& name) {
  std::string h;
  const fs::path summary_path = dir.parent_path() / (name + ".json");
  json s;
  if (fs::exists(summary_path)) s = read_json(summary_path);
  const std::string chosen = str(s, "model", "?");
  h += fmt::format("<h3 id=\"id-{0}\">{0}</h3>\n", esc(name));
  if (!s.is_null()) {
    h += fmt::format(
        "<p>Chosen model: <b>{}</b> (lowest held-out mean absolute error when held-out logs are "
        "given, else training). Logs hash {}.</p>\n",
        esc(chosen), esc(str(s, "logs_hash", "?")));
    if (s.contains("models")) {
      std::vector<std::vector<std::string>> rows;
      for (const auto& m : s["models"]) {
        const std::string mn = str(m, "model");
        rows.push_back({mn == chosen ? "<b>" + esc(mn) + "</b>" : esc(mn),
                        fixed(1e3 * num(m, "train_mae_rad"), 2),
                        fixed(1e3 * num(m, "holdout_mae_rad"), 2), sig(num(m, "cost")),
                        fmt::format("{}", m.value("iterations", 0)),
                        fixed(num(m, "fit_time_s"), 2)});
      }
      h += table({"model", "train MAE [mrad]", "held-out MAE [mrad]", "cost ½Σr² [rad²]",
                  "iterations", "fit time [s]"},
                 rows);
    }
    if (s.contains("parameters")) {
      std::vector<std::vector<std::string>> rows;
      for (const auto& [pname, p] : s["parameters"].items()) {
        const double v = num(p, "value"), sd = num(p, "stddev");
        rows.push_back({esc(pname), sig(v), sig(sd), esc(str(p, "unit")),
                        v != 0.0 ? fixed(100.0 * sd / std::abs(v), 1) : "–"});
      }
      h += "<p>Parameters of the chosen model, ± one standard deviation (Ceres covariance "
           "scaled by the residual variance):</p>\n";
      h += table({"parameter", "value", "± σ", "unit", "σ / |value| [%]"}, rows);
    }
    std::vector<std::vector<std::string>> derived;
    if (s.contains("stiffness_nm_per_rad")) {
      for (const auto& k : s["stiffness_nm_per_rad"]) {
        derived.push_back({fmt::format("stiffness K_s at kp {} (eq. 4)", num(k, "kp")),
                           sig(num(k, "value")), sig(num(k, "stddev")), "N·m/rad"});
      }
    }
    if (s.contains("back_emf_damping_nm_s_per_rad")) {
      const auto& b = s["back_emf_damping_nm_s_per_rad"];
      derived.push_back({"back-EMF damping B_e = k_t²/R", sig(num(b, "value")),
                         sig(num(b, "stddev")), "N·m·s/rad"});
    }
    if (s.contains("friction_bound")) {
      const auto& f = s["friction_bound"];
      derived.push_back(
          {fmt::format("friction bound (eq. 2), covers {:.1f}% of samples",
                       100.0 * num(f, "coverage_achieved")),
           fmt::format("{} + {}|q| + {}q̇²", sig(num(f, "v0_nm")), sig(num(f, "v1_nm_per_rad")),
                       sig(num(f, "v2_nm_s2_per_rad2"))),
           "", "N·m"});
    }
    if (!derived.empty()) h += table({"derived", "value", "± σ", "unit"}, derived);
    if (s.contains("per_log")) {
      std::vector<std::vector<std::string>> rows;
      for (const auto& l : s["per_log"]) {
        rows.push_back({esc(fs::path(str(l, "name")).filename().string()), esc(str(l, "role")),
                        fixed(1e3 * num(l, "mae_rad"), 2),
                        fixed(num(l, "residual_lag1_autocorrelation"), 3)});
      }
      h +=
          table({"log", "role", "free-rollout MAE [mrad]", "residual lag-1 autocorrelation"}, rows);
    }
  }
  // One figure per log: position with the model's 95% band, and the error with the band.
  std::vector<fs::path> fits;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    if (f.size() > 8 && f.substr(f.size() - 8) == ".fit.csv") fits.push_back(e.path());
  }
  std::sort(fits.begin(), fits.end());
  if (fits.empty()) {
    h += "<p class=\"warn\">No per-log fit data (*.fit.csv) in " + esc(dir.string()) + ".</p>\n";
  }
  std::set<std::string> holdout;
  if (s.contains("per_log")) {
    for (const auto& l : s["per_log"]) {
      if (str(l, "role") == "holdout") holdout.insert(fs::path(str(l, "name")).stem().string());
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
        gq(d), gq(stem), role, gq(chosen));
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

// ------------------------------------------------------------------ tuning

std::string tuning_section(Report& rep, const fs::path& dir) {
  const json s = read_json(dir / "tune.json");
  std::string h;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> names;
  std::vector<double> rms_default, rms_tuned, rms_kin;
  for (const auto& j : s.value("jobs", json::array())) {
    const std::string name = str(j, "name");
    names.push_back(name);
    rms_default.push_back(1e3 * num(j, "holdout_default_rms_error_rad"));
    rms_tuned.push_back(1e3 * num(j, "holdout_tuned_rms_error_rad"));
    rms_kin.push_back(1e3 * num(j, "holdout_kinematic_rms_error_rad"));
    const double d = num(j, "holdout_default_cost"), t = num(j, "holdout_tuned_cost");
    rows.push_back({esc(name), esc(str(j, "controller")),
                    sig(num(j, "default_cost")) + " → " + sig(num(j, "tuned_cost")),
                    sig(d) + " → " + sig(t) + fmt::format(" ({:+.0f}%)", 100.0 * (t / d - 1.0)),
                    fixed(rms_default.back(), 2) + " → " + fixed(rms_tuned.back(), 2),
                    fixed(rms_kin.back(), 2), fmt::format("{}", j.value("evaluations", 0)),
                    fixed(num(j, "wall_time_s"), 1), esc(str(j, "termination"))});
  }
  h += "<p>Costs are the batch's weighted sum (SPEC §6) over its training scenarios; the "
       "held-out columns score the same gains on scenarios the optimiser never saw.</p>\n";
  h += table(
      {"job", "controller", "training cost, default → tuned", "held-out cost, default → tuned",
       "held-out RMS error [mrad], default → tuned", "kinematic control, held-out RMS [mrad]",
       "evaluations", "wall time [s]", "termination"},
      rows);
  // Convergence: best cost so far against the evaluation, per job, from the checkpoints.
  std::string plot_cmd;
  int series = 0;
  for (const std::string& name : names) {
    std::vector<fs::path> cps;
    if (fs::exists(dir / "tune")) {
      for (const auto& e : fs::directory_iterator(dir / "tune")) {
        const std::string f = e.path().filename().string();
        if (f.rfind(name + ".", 0) == 0 && f.find(".checkpoint.jsonl") != std::string::npos)
          cps.push_back(e.path());
      }
    }
    if (cps.empty()) continue;
    std::sort(cps.begin(), cps.end());
    std::ifstream in(cps.back());
    std::vector<double> idx, cost, best;
    std::string line;
    int lineno = 0;
    double b = INFINITY;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.empty()) continue;
      json e;
      try {
        e = json::parse(line);
      } catch (const json::parse_error&) {
        throw InputError(cps.back().string(), lineno, "", "not a JSON line");
      }
      const double c = num(e, "cost");
      idx.push_back(static_cast<double>(idx.size()));
      cost.push_back(c);
      if (std::isfinite(c)) b = std::min(b, c);
      best.push_back(b);
    }
    const std::string d = rep.data("convergence-" + name, {idx, cost, best});
    plot_cmd += fmt::format(
        "{}'{}' u 1:2 w p pt 7 ps 0.35 lc {} notitle, '' u 1:3 w steps lw 2 "
        "lc {} t '{}'",
        series ? ", " : "plot ", gq(d), series + 1, series + 1, gq(name));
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
      xtics += fmt::format("{}'{}' {}", i ? ", " : "", gq(names[i]), i);
    h += rep.figure(
        "tune-holdout",
        fmt::format("set style data histogram\nset style histogram cluster gap 1\n"
                    "set style fill solid 0.8 border -1\nset boxwidth 0.9\nset logscale y\n"
                    "set ylabel 'held-out RMS error [mrad]'\nset xtics ({})\nset yrange [*:*]\n"
                    "plot '{}' u 2 t 'kinematic control' lc rgb '#999999', '' u 3 t 'default "
                    "gains' lc rgb '#1f77b4', '' u 4 t 'tuned gains' lc rgb '#2ca02c'\n",
                    xtics, gq(d)),
        "Held-out tracking error of every tuned controller, against its default gains and "
        "kinematic control on the same held-out scenarios (log scale).",
        900, 380);
  }
  return h;
}

// ------------------------------------------------------------------ closed loop

std::string compare_section(Report& rep, const fs::path& dir) {
  const json s = read_json(dir / "compare.json");
  std::string h = fmt::format(
      "<p>Scenario: {}, {} trajectory of {} s, payload × {} (the controllers know × 1), bus "
      "latency {} ms, position noise {} mrad, seed {} — a scenario none of the tuned gains "
      "was tuned on.</p>\n",
      esc(str(s, "robot")), esc(str(s, "trajectory")), sig(num(s, "duration_s")),
      sig(num(s, "payload_scale")), sig(1e3 * num(s, "latency_s")),
      sig(1e3 * num(s, "position_noise_rad")),
      s.contains("seed") ? fmt::format("{}", s["seed"].get<long long>()) : std::string("–"));
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> names;
  std::vector<double> rms, tv, kin_rms;
  for (const auto& c : s.value("controllers", json::array())) {
    names.push_back(str(c, "controller"));
    rms.push_back(1e3 * num(c, "rms_error_rad"));
    tv.push_back(num(c, "tv_cmd_rad_per_s"));
    rows.push_back({esc(names.back()), esc(fs::path(str(c, "gains", "defaults")).filename()),
                    fixed(rms.back(), 2), fixed(1e3 * num(c, "max_error_rad"), 2),
                    fixed(tv.back(), 3), fixed(num(c, "mean_abs_torque_nm"), 3),
                    fixed(100.0 * num(c, "pwm_saturation_fraction"), 1),
                    fixed(100.0 * num(c, "converter_saturation_fraction"), 1),
                    c.value("diverged", false) ? "yes" : "no"});
  }
  h += table({"controller", "gains", "RMS error [mrad]", "max error [mrad]",
              "TV(goal) [rad/s] (chattering)", "mean |τ| [N·m]", "PWM saturated [%]",
              "converter saturated [%]", "diverged"},
             rows);
  if (names.empty()) return h;
  // Bars: RMS (log) and the goal's total variation per second (chattering).
  {
    std::vector<double> x;
    for (size_t i = 0; i < names.size(); ++i) x.push_back(static_cast<double>(i));
    const std::string d = rep.data("compare-bars", {x, rms, tv});
    std::string xtics;
    for (size_t i = 0; i < names.size(); ++i)
      xtics += fmt::format("{}'{}' {}", i ? ", " : "", gq(names[i]), i);
    h += rep.figure(
        "compare-bars",
        fmt::format("set multiplot layout 1,2\nset style fill solid 0.8 border -1\n"
                    "set boxwidth 0.7\nset xtics ({0}) rotate by -30\nset xrange [-0.6:{2}]\n"
                    "set logscale y\nset ylabel 'RMS tracking error [mrad]'\nset title 'tracking'\n"
                    "plot '{1}' u 1:2 w boxes lc rgb '#1f77b4' notitle\nunset logscale y\n"
                    "set yrange [0:*]\nset ylabel 'TV(goal) [rad/s]'\nset title 'chattering: "
                    "total variation of the goal per second'\n"
                    "plot '{1}' u 1:3 w boxes lc rgb '#ff7f0e' notitle\nunset multiplot\n",
                    xtics, gq(d), static_cast<double>(names.size()) - 0.4),
        "Every controller on the held-out scenario: RMS tracking error (log scale) and "
        "chattering, the total variation per second of the goal positions sent to the servos.",
        1000, 420);
  }
  // Tracking error of every controller, per joint.
  std::map<std::string, CsvTable> logs;
  for (const auto& n : names) {
    const fs::path p = dir / "compare" / (n + ".csv");
    if (fs::exists(p)) logs.emplace(n, read_csv_file(p.string()));
  }
  if (logs.empty()) {
    h += "<p class=\"warn\">No per-controller logs (compare/*.csv): no time plots.</p>\n";
    return h;
  }
  const std::vector<std::string> joints = joints_of(logs.begin()->second, "q_d.");
  const int nj = static_cast<int>(joints.size());
  // The error axis covers the controllers within 4× the best RMS: the others (named in the
  // caption) would flatten them; their numbers are in the table.
  const double best_rms = *std::min_element(rms.begin(), rms.end());
  std::vector<std::string> shown, clipped;
  for (size_t i = 0; i < names.size(); ++i)
    (rms[i] <= 4.0 * best_rms ? shown : clipped).push_back(names[i]);
  double ymax = 0.0;
  std::string body = fmt::format("set multiplot layout {},1 title 'tracking error q − q_d'\n", nj);
  std::map<std::string, std::string> data_of;
  for (const auto& [n, t] : logs) {
    std::vector<std::vector<double>> cols{column(t, "t")};
    for (const auto& j : joints) {
      const auto q =
          column(t, "q_true." + j).empty() ? column(t, "q." + j) : column(t, "q_true." + j);
      const auto qd = column(t, "q_d." + j), cmd = column(t, "q_cmd." + j);
      std::vector<double> e(q.size()), c(q.size());
      for (size_t k = 0; k < q.size(); ++k) {
        e[k] = 1e3 * (q[k] - qd[k]);
        c[k] = 1e3 * (cmd[k] - qd[k]);
        if (std::find(shown.begin(), shown.end(), n) != shown.end())
          ymax = std::max(ymax, std::abs(e[k]));
      }
      cols.push_back(e);
      cols.push_back(c);
      cols.push_back(column(t, "s." + j));
      cols.push_back(column(t, "k_hat." + j));
    }
    data_of[n] = rep.data("compare-" + n, cols);
  }
  ymax = ymax > 0.0 ? 1.1 * ymax : 1.0;
  // One panel per joint, every controller's column `first + 4 j` of its data file [mrad].
  auto every_controller = [&](int first, const std::string& per_panel) {
    std::string b;
    for (int j = 0; j < nj; ++j) {
      b += fmt::format("set ylabel '{} [mrad]'\n{}", gq(joints[j]), per_panel);
      b += j == nj - 1 ? "set xlabel 'time [s]'\n" : "unset xlabel\n";
      int i = 0;
      for (const auto& n : names) {
        if (!data_of.count(n)) continue;
        b += fmt::format("{}'{}' u 1:{} w l lw 1.1 lc {} t '{}'", i ? ", " : "plot ",
                         gq(data_of[n]), first + 4 * j, i + 1, gq(n));
        ++i;
      }
      b += "\n";
    }
    return b + "unset multiplot\n";
  };
  body += every_controller(2, fmt::format("set yrange [{}:{}]\n", -ymax, ymax));
  std::string clip_note;
  if (!clipped.empty()) {
    clip_note = " The error axis is scaled to the controllers within 4× the best RMS; ";
    for (size_t i = 0; i < clipped.size(); ++i) clip_note += (i ? ", " : "") + clipped[i];
    clip_note += " leave it (see the table).";
  }
  h += rep.figure(
      "compare-tracking", body,
      "Tracking error of every controller on the held-out scenario, per joint." + clip_note, 1000,
      260 * nj + 60);
  // Chattering up close: the goal sent to the servo minus the reference, 1 s of the run.
  {
    const double t_end = num(s, "duration_s", 10.0);
    const double t0 = std::max(0.0, 0.5 * t_end - 0.5), t1 = t0 + 1.0;
    std::string b = fmt::format(
        "set multiplot layout {},1 title 'goal sent to the servo minus the reference, {:.1f} to "
        "{:.1f} s (chattering shows as fast oscillation)'\nset xrange [{}:{}]\n",
        nj, t0, t1, t0, t1);
    b += every_controller(3, "");
    h += rep.figure("compare-goal", b,
                    "The goal positions every controller sends (minus the reference) over one "
                    "second: the converter turns the torque into this offset; chattering shows "
                    "as fast oscillation.",
                    1000, 240 * nj + 60);
  }
  // Sliding variable and adaptive gain of every controller that has them.
  for (const auto& n : names) {
    if (!logs.count(n)) continue;
    bool has = false;
    for (const auto& j : joints) {
      for (const double v : column(logs.at(n), "s." + j)) has = has || v != 0.0;
    }
    if (!has) continue;
    std::string b = fmt::format(
        "set multiplot layout 2,{} title '{}: sliding variable and "
        "switching (adaptive) gain'\n",
        nj, gq(n));
    for (int row = 0; row < 2; ++row) {
      for (int j = 0; j < nj; ++j) {
        b += fmt::format("set title '{}'\nset ylabel '{}'\n", gq(joints[j]),
                         row == 0 ? "sliding variable s [rad]" : "switching gain K [rad/s²]");
        b += row == 1 ? "set xlabel 'time [s]'\n" : "unset xlabel\n";
        b += fmt::format("plot '{}' u 1:{} w l lc rgb '{}' notitle\n", gq(data_of[n]),
                         4 + 4 * j + row, row == 0 ? "#3366cc" : "#339933");
      }
    }
    b += "unset multiplot\n";
    h += rep.figure("compare-sliding-" + n, b,
                    n + ": the sliding variable s of each joint and the switching gain its "
                        "adaptation law sets (SPEC §3), on the held-out scenario.",
                    1000, 560);
  }
  return h;
}

// ------------------------------------------------------------------ deployment

std::string deploy_section(Report& rep, const fs::path& dir) {
  const json s = read_json(dir / "deploy.json");
  std::string h = table(
      {"stop", "RMS error [mrad]", "period p50 [ms]", "period p99 [ms]", "periods", "overruns",
       "time-outs", "CRC errors", "goals outside limits"},
      {{esc(str(s, "stop_reason")), fixed(1e3 * num(s, "rms_error_rad"), 2),
        fixed(num(s, "loop_period_p50_ms"), 3), fixed(num(s, "loop_period_p99_ms"), 3),
        fmt::format("{}", s.value("periods", 0)), fmt::format("{}", s.value("overruns", 0)),
        fmt::format("{}", s.value("timeouts", 0)), fmt::format("{}", s.value("crc_errors", 0)),
        fmt::format("{}", s.value("goals_outside_limits", 0))}});
  fs::path log = str(s, "log");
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
    b += fmt::format("set ylabel '{} [rad]'\n", gq(joints[j]));
    b += j == nj - 1 ? "set xlabel 'time [s]'\n" : "unset xlabel\n";
    b += fmt::format(
        "plot '{0}' u 1:{1} w l lc rgb '#999999' t 'goal', '' u 1:{2} w l lw 1.3 "
        "lc rgb '#1f77b4' t 'position read'\n",
        gq(d), 2 + 2 * j, 3 + 2 * j);
  }
  b += "unset multiplot\n";
  h += rep.figure("deploy", b,
                  "The deployed controller on the bus: goal positions written and positions "
                  "read back, per joint (move to home, then the multi-sine).",
                  1000, 220 * nj + 60);
  return h;
}

const char* kStyle = R"(body{font-family:sans-serif;max-width:1060px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.4}h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;margin-top:2em}
table{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}td,th{border:1px solid #ccc;
padding:3px 8px;text-align:right}th{background:#f3f3f3}td:first-child{text-align:left}
figure{margin:1em 0}img{max-width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:0.9em;color:#555}.warn{color:#a33}nav a{margin-right:1em}
code{background:#f5f5f5;padding:0 3px})";

// After loading, the page notes how many of its images rendered (for scripts/check-report.sh;
// the page reads the same without it).
const char* kCheckScript = R"(<script>
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; ++i) if (imgs[i].complete && imgs[i].naturalWidth > 0) ++ok;
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-images-rendered', ok);
});
</script>)";

int run_report(const ReportArgs& a) {
  const fs::path dir = a.dir;
  if (!fs::is_directory(dir)) {
    throw InputError(a.dir, "",
                     "not a directory (give the output directory of the main job "
                     "or of a stage)");
  }
  const fs::path out = a.out.empty() ? dir / "report" : fs::path(a.out);
  const auto t0 = std::chrono::steady_clock::now();
  Report rep(out, a.max_points);
  struct Section {
    std::string id, title, html;
  };
  std::vector<Section> sections;
  auto progress = [&](const std::string& what) {
    if (!a.quiet) std::printf("report: %s\n", what.c_str());
    std::fflush(stdout);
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
    throw InputError(a.dir, "",
                     "no stage output found (expected <name>/identification.yaml, tune.json, "
                     "compare.json or deploy.json)");
  }
  const std::time_t now = std::time(nullptr);
  char when[64];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  std::string html = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>{0}</title>\n"
      "<style>{1}</style></head>\n<body>\n<h1>{0}</h1>\n<p>From <code>{2}</code>, written {3} "
      "by <code>smc report</code> ({4} plots). Units are in every column name.</p>\n<nav>",
      esc(a.title), kStyle, esc(fs::absolute(dir).lexically_normal().string()), when, rep.plots);
  for (const auto& s : sections) html += fmt::format("<a href=\"#{}\">{}</a>", s.id, esc(s.title));
  html += "</nav>\n";
  for (const auto& s : sections) {
    html += fmt::format("<h2 id=\"{}\">{}</h2>\n{}", s.id, esc(s.title), s.html);
  }
  if (!rep.warnings.empty()) {
    html += "<h2>Warnings</h2><ul>";
    for (const auto& w : rep.warnings) html += "<li>" + esc(w) + "</li>";
    html += "</ul>\n";
  }
  html += kCheckScript;
  html += "\n</body></html>\n";
  rep.publish(html);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) {
    std::printf("report: %zu sections, %d plots in %.1f s: %s\n", sections.size(), rep.plots, wall,
                (out / "index.html").string().c_str());
    for (const auto& w : rep.warnings) std::fprintf(stderr, "smc report: warning: %s\n", w.c_str());
  }
  return rep.warnings.empty() ? 0 : 3;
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
  sub->add_option("--out", args->out, "Report directory (default DIR/report)");
  sub->add_option("--title", args->title, "Page title")->capture_default_str();
  sub->add_option("--max-points", args->max_points, "Points per plotted series (decimated)")
      ->capture_default_str()
      ->check(CLI::Range(100, 1000000));
  sub->add_flag("--quiet", args->quiet, "Print nothing on success");
  return [args] { return run_report(*args); };
}

}  // namespace smc::app
