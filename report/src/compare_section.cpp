#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "sections.h"
#include "smc/common/error.h"
#include "smc/control/run_summary.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"

namespace smc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------ parse step
// `smc compare --json`, read back through the control library's own conversion.
control::CompareSummary parse_compare(const fs::path& path) {
  const json j = read_json(path);
  try {
    return j.get<control::CompareSummary>();
  } catch (const json::exception& e) {
    throw InputError(path.string(), "", fmt::format("not a compare summary ({})", e.what()));
  }
}

}  // namespace

std::string compare_section(Stage& rep, const fs::path& dir) {
  const control::CompareSummary s = parse_compare(dir / "compare.json");
  std::string h = fmt::format(
      "<p>Scenario: {}, {} trajectory of {} s, payload × {} (the controllers know × 1), bus "
      "latency {} ms, position noise {} mrad, seed {} — a scenario none of the tuned gains "
      "was tuned on.</p>\n",
      escape_html(s.robot), escape_html(s.trajectory), sig(s.duration_s), sig(s.payload_scale),
      sig(1e3 * s.latency_s), sig(1e3 * s.position_noise_rad), fmt::format("{}", s.seed));
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> names;
  std::vector<double> rms, tv;
  for (const control::RunSummary& c : s.controllers) {
    names.push_back(c.controller);
    rms.push_back(1e3 * c.rms_error_rad);
    tv.push_back(c.tv_cmd_rad_per_s);
    rows.push_back({escape_html(names.back()),
                    escape_html(c.gains.empty() ? std::string("defaults")
                                                : fs::path(c.gains).filename().string()),
                    fixed(rms.back(), 2), fixed(1e3 * c.max_error_rad, 2), fixed(tv.back(), 3),
                    fixed(c.mean_abs_torque_nm, 3), fixed(100.0 * c.pwm_saturation_fraction, 1),
                    fixed(100.0 * c.converter_saturation_fraction, 1), c.diverged ? "yes" : "no"});
  }
  h += html_table({"controller", "gains", "RMS error [mrad]", "max error [mrad]",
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
      xtics += fmt::format("{}'{}' {}", i ? ", " : "", gnuplot_quote(names[i]), i);
    h += rep.figure(
        "compare-bars",
        fmt::format("set multiplot layout 1,2\nset style fill solid 0.8 border -1\n"
                    "set boxwidth 0.7\nset xtics ({0}) rotate by -30\nset xrange [-0.6:{2}]\n"
                    "set logscale y\nset ylabel 'RMS tracking error [mrad]'\nset title 'tracking'\n"
                    "plot '{1}' u 1:2 w boxes lc rgb '#1f77b4' notitle\nunset logscale y\n"
                    "set yrange [0:*]\nset ylabel 'TV(goal) [rad/s]'\nset title 'chattering: "
                    "total variation of the goal per second'\n"
                    "plot '{1}' u 1:3 w boxes lc rgb '#ff7f0e' notitle\nunset multiplot\n",
                    xtics, gnuplot_quote(d), static_cast<double>(names.size()) - 0.4),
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
      b += fmt::format("set ylabel '{} [mrad]'\n{}", gnuplot_quote(joints[j]), per_panel);
      b += j == nj - 1 ? "set xlabel 'time [s]'\n" : "unset xlabel\n";
      int i = 0;
      for (const auto& n : names) {
        if (!data_of.count(n)) continue;
        b += fmt::format("{}'{}' u 1:{} w l lw 1.1 lc {} t '{}'", i ? ", " : "plot ",
                         gnuplot_quote(data_of[n]), first + 4 * j, i + 1, gnuplot_quote(n));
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
    const double t_end = s.duration_s;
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
        nj, gnuplot_quote(n));
    for (int row = 0; row < 2; ++row) {
      for (int j = 0; j < nj; ++j) {
        b += fmt::format("set title '{}'\nset ylabel '{}'\n", gnuplot_quote(joints[j]),
                         row == 0 ? "sliding variable s [rad]" : "switching gain K [rad/s²]");
        b += row == 1 ? "set xlabel 'time [s]'\n" : "unset xlabel\n";
        b += fmt::format("plot '{}' u 1:{} w l lc rgb '{}' notitle\n", gnuplot_quote(data_of[n]),
                         4 + 4 * j + row, row == 0 ? "#3366cc" : "#339933");
      }
    }
    b += "unset multiplot\n";
    h += rep.figure("compare-sliding-" + n, b,
                    n + ": the sliding variable s of each joint and the switching gain its "
                        "adaptation law sets (SPEC §4), on the held-out scenario.",
                    1000, 560);
  }
  return h;
}

}  // namespace smc::report
