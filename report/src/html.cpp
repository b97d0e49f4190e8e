#include "smc/report/html.h"

#include <fmt/format.h>

#include <cmath>

namespace smc::report {
namespace {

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

}  // namespace

std::string escape_html(const std::string& s) {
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

std::string fixed(double v, int digits) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "–";
}

std::string sig(double v) {
  return std::isfinite(v) ? fmt::format("{:.4g}", v) : "–";
}

std::string html_table(const std::vector<std::string>& header,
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

std::string html_page(const PageInfo& info, const std::vector<HtmlSection>& sections,
                      const std::vector<std::string>& warnings) {
  std::string html = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>{0}</title>\n"
      "<style>{1}</style></head>\n<body>\n<h1>{0}</h1>\n<p>From <code>{2}</code>, written {3} "
      "by <code>smc report</code> ({4} plots). Units are in every column name.</p>\n<nav>",
      escape_html(info.title), kStyle, escape_html(info.source_dir), info.written, info.plots);
  for (const auto& s : sections)
    html += fmt::format("<a href=\"#{}\">{}</a>", s.id, escape_html(s.title));
  html += "</nav>\n";
  for (const auto& s : sections) {
    html += fmt::format("<h2 id=\"{}\">{}</h2>\n{}", s.id, escape_html(s.title), s.html);
  }
  if (!warnings.empty()) {
    html += "<h2>Warnings</h2><ul>";
    for (const auto& w : warnings) html += "<li>" + escape_html(w) + "</li>";
    html += "</ul>\n";
  }
  html += kCheckScript;
  html += "\n</body></html>\n";
  return html;
}

}  // namespace smc::report
