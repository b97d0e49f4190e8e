#include "stage.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "smc/common/atomic_file.h"
#include "smc/common/stale_scratch.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"

namespace smc::report {

namespace fs = std::filesystem;

Stage::Stage(fs::path out, int max_points) : final_(std::move(out)), max_points_(max_points) {
  work_ = fs::temp_directory_path() / fmt::format("smc-report-{}", ::getpid());
  const std::string staging = fmt::format(".{}.tmp-", final_.filename().string());
  out_ = final_.parent_path() / fmt::format("{}{}", staging, ::getpid());
  remove_stale_plot_scratch();
  remove_stale_scratch(final_.parent_path().empty() ? "." : final_.parent_path(), staging,
                       kStaleScratchAge);
  std::error_code stale;  // what a killed run of a process with this PID left
  fs::remove_all(work_, stale);
  fs::remove_all(out_, stale);
  fs::create_directories(work_);
  fs::create_directories(out_);
}

Stage::~Stage() {
  std::error_code ec;
  fs::remove_all(work_, ec);
  fs::remove_all(out_, ec);
}

void Stage::publish(const std::string& index_html) {
  fs::create_directories(final_);
  for (const auto& e : fs::directory_iterator(out_)) {
    fs::rename(e.path(), final_ / e.path().filename());
  }
  write_file_atomic((final_ / "index.html").string(), index_html);
}

std::string Stage::data(const std::string& name, const std::vector<std::vector<double>>& columns) {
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

std::string Stage::figure(const std::string& name, const std::string& body,
                          const std::string& caption, int width, int height) {
  const std::string png = (out_ / (name + ".png")).string();
  const std::string tmp = png + ".tmp";
  const std::string script = fmt::format(
      "set terminal pngcairo noenhanced size {},{} font 'sans,9'\nset output '{}'\n"
      "set grid\nset key top right font 'sans,8'\n{}",
      width, height, gnuplot_quote(tmp), body);
  std::string error;
  if (!run_gnuplot(script, tmp, png, error)) {
    warnings.push_back(name + ": " + error);
    return "<p class=\"warn\">No plot " + escape_html(name) + ": " + escape_html(error) + "</p>\n";
  }
  ++plots;
  return fmt::format(
      "<figure><img src=\"{0}.png\" alt=\"{1}\" width=\"{2}\" height=\"{3}\">"
      "<figcaption>{1}</figcaption></figure>\n",
      escape_html(name), escape_html(caption), width, height);
}

}  // namespace smc::report
