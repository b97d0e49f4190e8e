#include "smc/report/plot.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "smc/common/stale_scratch.h"

namespace smc::report {

bool have_gnuplot() {
  return std::system("command -v gnuplot > /dev/null 2>&1") == 0;
}

std::string gnuplot_quote(const std::string& text) {
  std::string o;
  for (const char c : text) {
    o += c;
    if (c == '\'') o += '\'';
  }
  return o;
}

void remove_stale_plot_scratch() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::error_code ec;
    const std::filesystem::path tmp = std::filesystem::temp_directory_path(ec);
    if (ec) return;
    for (const char* prefix : {"smc-gnuplot-", "smc-plot-", "smc-report-"}) {
      remove_stale_scratch(tmp, prefix, kStaleScratchAge);
    }
  });
}

bool run_gnuplot(const std::string& script, const std::string& tmp_output,
                 const std::string& output, std::string& error) {
  namespace fs = std::filesystem;
  if (!have_gnuplot()) {
    error = "gnuplot not found (install gnuplot-nox); plot skipped";
    return false;
  }
  remove_stale_plot_scratch();
  static int counter = 0;
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("smc-gnuplot-{}-{}", ::getpid(), counter++);
  std::error_code stale;
  fs::remove_all(dir, stale);  // one a killed run of a process with this PID left
  fs::create_directories(dir);
  const fs::path script_path = dir / "plot.gp";
  std::ofstream(script_path) << script;
  const int rc = std::system(
      fmt::format("gnuplot '{}' 2> '{}'", script_path.string(), (dir / "err.txt").string())
          .c_str());
  std::error_code ec;
  const bool ok = rc == 0 && fs::exists(tmp_output) && fs::file_size(tmp_output, ec) > 0;
  if (ok) {
    fs::rename(tmp_output, output);
  } else {
    std::ifstream err(dir / "err.txt");
    std::string line, all;
    while (std::getline(err, line)) all += line + " ";
    error = "gnuplot failed: " + all;
    fs::remove(tmp_output, ec);
  }
  fs::remove_all(dir, ec);
  return ok;
}

bool plot_closed_loop(const control::ClosedLoopResult& r, const std::string& png_path,
                      std::string& error) {
  namespace fs = std::filesystem;
  if (!have_gnuplot()) {
    error = "gnuplot not found (install gnuplot-nox); plot skipped";
    return false;
  }
  remove_stale_plot_scratch();
  const fs::path dir = fs::temp_directory_path() / fmt::format("smc-plot-{}", ::getpid());
  std::error_code stale;
  fs::remove_all(dir, stale);  // one a killed run of a process with this PID left
  fs::create_directories(dir);
  const fs::path data = dir / "run.dat";
  {
    std::ofstream out(data);
    for (const auto& rec : r.records) {
      out << rec.time_s;
      for (size_t j = 0; j < r.joint_names.size(); ++j) {
        out << ' ' << rec.reference_rad[j] << ' ' << rec.position_rad[j] << ' ' << rec.goal_rad[j]
            << ' ' << (rec.position_rad[j] - rec.reference_rad[j]) * 1e3 << ' '
            << rec.sliding_rad[j] << ' ' << rec.switching_gain_rad_s2[j];
      }
      out << '\n';
    }
  }
  const int n = static_cast<int>(r.joint_names.size());
  const std::string tmp_png = png_path + ".tmp.png";
  std::string script = fmt::format(
      "set terminal pngcairo noenhanced size {},{} font 'sans,9'\nset output '{}'\n"
      "set multiplot layout 4,{} title '{}: tracking (true position), error, sliding "
      "variable, switching gain'\nset grid\nset key top right font 'sans,8'\n",
      420 * n + 80, 900, tmp_png, n, r.controller);
  const char* rows[] = {"position [rad]", "error q - q_d [mrad]", "sliding s [rad]",
                        "switching gain [rad/s²]"};
  for (int row = 0; row < 4; ++row) {
    for (int j = 0; j < n; ++j) {
      const int c = 2 + 6 * j;  // first column of joint j
      script += fmt::format("set title '{}'\nset ylabel '{}'\n", r.joint_names[j], rows[row]);
      script += row == 3 ? "set xlabel 'time [s]'\n" : "unset xlabel\n";
      if (row == 0) {
        script += fmt::format(
            "plot '{0}' u 1:{1} w l lw 1.5 t 'q_d', '' u 1:{2} w l t 'q', '' u 1:{3} w l lc "
            "rgb '#999999' t 'goal'\n",
            data.string(), c, c + 1, c + 2);
      } else if (row == 1) {
        script +=
            fmt::format("plot '{}' u 1:{} w l lc rgb '#cc3333' notitle\n", data.string(), c + 3);
      } else if (row == 2) {
        script +=
            fmt::format("plot '{}' u 1:{} w l lc rgb '#3366cc' notitle\n", data.string(), c + 4);
      } else {
        script +=
            fmt::format("plot '{}' u 1:{} w l lc rgb '#339933' notitle\n", data.string(), c + 5);
      }
    }
  }
  script += "unset multiplot\n";
  const bool ok = run_gnuplot(script, tmp_png, png_path, error);
  std::error_code ec;
  fs::remove_all(dir, ec);
  return ok;
}

void plot_convergence(const std::vector<double>& history, const std::string& png,
                      const std::string& title) {
  namespace fs = std::filesystem;
  if (!have_gnuplot()) return;
  const std::string data = png + ".dat", tmp = png + ".tmp.png";
  {
    std::ofstream out(data);
    for (size_t k = 0; k < history.size(); ++k) out << k + 1 << ' ' << history[k] << '\n';
  }
  const std::string script = fmt::format(
      "set terminal pngcairo noenhanced size 800,420 font 'sans,9'\nset output '{}'\n"
      "set title '{}'\nset xlabel 'evaluation'\nset ylabel 'best cost J'\nset grid\n"
      "set logscale y\nplot '{}' u 1:2 w steps lw 2 notitle\n",
      gnuplot_quote(tmp), gnuplot_quote(title), gnuplot_quote(data));
  std::string error;  // best effort (header): a failed plot is not reported
  run_gnuplot(script, tmp, png, error);
  std::error_code ec;
  fs::remove(data, ec);
}

bool plot_fit_trace(const std::string& csv_path, const std::string& png_path,
                    const std::string& title, std::string& error) {
  const std::string tmp = png_path + ".tmp.png";
  const std::string script = fmt::format(
      "set terminal pngcairo noenhanced size 900,420 font 'sans,9'\nset output '{0}'\n"
      "set datafile separator ','\nset title '{1}'\nset xlabel 'time [s]'\n"
      "set ylabel 'position [rad]'\nset grid\nset key top right\n"
      "plot '{2}' u 1:5:6 every ::1 w filledcurves lc rgb '#f4b183' t 'model, 95% band', "
      "'' u 1:2 every ::1 w l lc rgb '#999999' t 'goal', '' u 1:3 every ::1 w l lw 1.5 "
      "lc rgb '#1f77b4' t 'measured', '' u 1:4 every ::1 w l lw 1.5 lc rgb '#d62728' "
      "t 'model (free rollout)', '' u 1:($7 < 1 ? -1.2 : 1/0) every ::1 w p pt 7 ps 0.2 "
      "lc rgb '#cc3333' t 'torque off'\n",
      gnuplot_quote(tmp), gnuplot_quote(title), gnuplot_quote(csv_path));
  return run_gnuplot(script, tmp, png_path, error);
}

}  // namespace smc::report
