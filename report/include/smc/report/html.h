// The HTML of the report: escaping, number cells, tables and the page around the sections
// (its style sheet and the small load handler scripts/check-report.sh reads). Static: no
// network, no script needed to read it.
#pragma once

#include <string>
#include <vector>

namespace smc::report {

// `text` with &, <, > and " replaced by their entities.
std::string escape_html(const std::string& text);

// `value` with `digits` decimals, or "–" when it is not finite.
std::string fixed(double value, int digits);

// `value` with four significant digits ({:.4g}), or "–" when it is not finite.
std::string sig(double value);

// An HTML table from a header and rows of cells (each already escaped or a plain number).
std::string html_table(const std::vector<std::string>& header,
                       const std::vector<std::vector<std::string>>& rows);

// One <h2> section of the page.
struct HtmlSection {
  std::string id;     // anchor of the section (navigation link target)
  std::string title;  // heading, plain text (escaped on output)
  std::string html;   // body, HTML
};

// What the page says about itself above the sections.
struct PageInfo {
  std::string title;       // page title and <h1>, plain text
  std::string source_dir;  // the stage output directory the report is made from
  std::string written;     // when it was written, e.g. "2026-12-16 06:10 UTC"
  int plots = 0;           // number of plots in the page
};

// The whole page: head and style, the navigation, the sections in order, the warnings (if
// any) and the load handler that records how many images rendered.
std::string html_page(const PageInfo& info, const std::vector<HtmlSection>& sections,
                      const std::vector<std::string>& warnings);

}  // namespace smc::report
