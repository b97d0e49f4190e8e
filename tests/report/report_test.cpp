// The report library: HTML building blocks (known answers), the page around the sections,
// and write_report on a stage output it makes itself (the tune summary written through
// tune::BatchSummary, read back by the tuning section), refusals naming the directory.
#include "smc/report/report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/report/html.h"
#include "smc/report/plot.h"
#include "smc/tune/batch_summary.h"

namespace smc::report {
namespace {

namespace fs = std::filesystem;

TEST(Html, EscapesTheFourSpecialCharacters) {
  EXPECT_EQ(escape_html("a<b & \"c\">d'"), "a&lt;b &amp; &quot;c&quot;&gt;d'");
  EXPECT_EQ(escape_html(""), "");
}

TEST(Html, NumberCells) {
  EXPECT_EQ(fixed(1.23456, 2), "1.23");
  EXPECT_EQ(fixed(NAN, 2), "–");
  EXPECT_EQ(sig(0.000123456), "0.0001235");
  EXPECT_EQ(sig(123456.0), "1.235e+05");
  EXPECT_EQ(sig(INFINITY), "–");
}

TEST(Html, Table) {
  EXPECT_EQ(html_table({"a", "b"}, {{"1", "2"}, {"3", "4"}}),
            "<table><thead><tr><th>a</th><th>b</th></tr></thead><tbody>\n"
            "<tr><td>1</td><td>2</td></tr>\n<tr><td>3</td><td>4</td></tr>\n</tbody></table>\n");
}

TEST(Html, PageHasNavigationSectionsWarningsAndTheCheckScript) {
  const std::string page =
      html_page({"T <1>", "/data", "2026-01-01 00:00 UTC", 2},
                {{"one", "First", "<p>x</p>\n"}, {"two", "Second & last", ""}}, {"w1: why"});
  EXPECT_EQ(page.rfind("<!DOCTYPE html>\n", 0), 0u);
  EXPECT_NE(page.find("<title>T &lt;1&gt;</title>"), std::string::npos);
  EXPECT_NE(page.find("<nav><a href=\"#one\">First</a><a href=\"#two\">Second &amp; last</a>"
                      "</nav>"),
            std::string::npos);
  EXPECT_NE(page.find("<h2 id=\"one\">First</h2>\n<p>x</p>\n"), std::string::npos);
  EXPECT_NE(page.find("(2 plots)"), std::string::npos);
  EXPECT_NE(page.find("<li>w1: why</li>"), std::string::npos);
  EXPECT_NE(page.find("data-images-rendered"), std::string::npos);
  EXPECT_NE(page.find("</body></html>\n"), std::string::npos);
}

TEST(Plot, GnuplotQuoteDoublesQuotes) {
  EXPECT_EQ(gnuplot_quote("it's 'x'"), "it''s ''x''");
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(WriteReport, RefusesAMissingOrEmptyDirectoryAndWritesNothing) {
  const fs::path empty = fresh_dir("smc_report_test_empty");
  try {
    write_report(empty.string(), "");
    FAIL() << "an empty directory was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), empty.string());
    EXPECT_NE(std::string(e.what()).find("no stage output found"), std::string::npos);
  }
  EXPECT_TRUE(fs::is_empty(empty));
  EXPECT_THROW(write_report((empty / "missing").string(), ""), InputError);
  ReportOptions bad;
  bad.max_points = 0;
  EXPECT_THROW(write_report(empty.string(), "", bad), std::invalid_argument);
}

TEST(WriteReport, RefusesATuneSummaryWithoutItsKeysNamingTheFile) {
  const fs::path dir = fresh_dir("smc_report_test_bad_tune");
  write_file_atomic((dir / "tune.json").string(), "{\"jobs\": [{\"name\": \"a\"}]}\n");
  try {
    write_report(dir.string(), "");
    FAIL() << "a tune summary without its keys was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), (dir / "tune.json").string());
    EXPECT_NE(std::string(e.what()).find("not a tune summary"), std::string::npos);
  }
}

TEST(WriteReport, RefusesCompareAndDeploySummariesWithoutTheirKeys) {
  for (const char* file : {"compare.json", "deploy.json"}) {
    const fs::path dir = fresh_dir("smc_report_test_bad_summary");
    write_file_atomic((dir / file).string(), "{\"robot\": \"cool3\"}\n");
    try {
      write_report(dir.string(), "");
      ADD_FAILURE() << file << " without its keys was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), (dir / file).string());
      EXPECT_NE(std::string(e.what()).find("summary"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir / "report"));
  }
}

TEST(WriteReport, TuningSectionFromABatchSummary) {
  const fs::path dir = fresh_dir("smc_report_test_tune");
  tune::JobSummary job;
  job.name = "job-a";
  job.controller = "tdc";
  job.default_cost = 2.0;
  job.tuned_cost = 1.0;
  job.holdout_default_cost = 4.0;
  job.holdout_tuned_cost = 3.0;
  job.holdout_default_rms_error_rad = 0.002;
  job.holdout_tuned_rms_error_rad = 0.001;
  job.holdout_kinematic_rms_error_rad = 0.01;
  job.evaluations = 7;
  job.termination = "budget";
  job.gains_file = "tune/job-a.gains.yaml";
  write_file_atomic((dir / "tune.json").string(),
                    nlohmann::json(tune::BatchSummary{{job}, 1.0}).dump(2) + "\n");
  std::vector<std::string> told;
  const ReportSummary s = write_report(
      dir.string(), "", {.progress = [&](const std::string& w) { told.push_back(w); }});
  EXPECT_EQ(told, std::vector<std::string>{"tuning"});
  EXPECT_EQ(s.sections, 1);
  EXPECT_EQ(s.index_path, (dir / "report" / "index.html").string());
  const std::string page = read_file(s.index_path);
  EXPECT_NE(page.find("<h2 id=\"tuning\">Tuning</h2>"), std::string::npos);
  EXPECT_NE(page.find("<td>job-a</td><td>tdc</td><td>2 → 1</td><td>4 → 3 (-25%)</td>"
                      "<td>2.00 → 1.00</td><td>10.00</td><td>–</td><td>7</td>"),
            std::string::npos);
  // No checkpoint: the page says so; the held-out bars are a plot (or a warning without
  // gnuplot), and every plot made is a PNG beside the page.
  EXPECT_NE(page.find("No checkpoints"), std::string::npos);
  EXPECT_EQ(s.plots + static_cast<int>(s.warnings.size()), 1);
  if (have_gnuplot()) {
    EXPECT_TRUE(fs::exists(dir / "report" / "tune-holdout.png"));
  }
  // Nothing is left beside the report: the staging folder was moved in and removed.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2);  // tune.json and report/
}

}  // namespace
}  // namespace smc::report
