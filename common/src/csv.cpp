#include "smc/common/csv.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <map>
#include <sstream>
#include <string_view>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"

namespace smc {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// A column name as a message's field: at most 40 characters.
std::string field_name(const std::string& c) {
  return c.size() <= 40 ? c : c.substr(0, 40) + "...";
}

// Why a line does not split as the header does, when the cause is a common one.
std::string separator_hint(const std::string& line) {
  if (line.find(';') != std::string::npos) {
    return ": the line holds ';' (semicolon-separated, decimal commas?): the toolkit reads "
           "comma-separated values with decimal points";
  }
  if (line.find('\t') != std::string::npos) {
    return ": the line holds tabs (tab-separated?): the toolkit reads comma-separated values";
  }
  return "";
}

}  // namespace

int CsvTable::column_index(const std::string& name) const {
  if (!column_lookup.empty()) {
    const auto it = column_lookup.find(name);
    return it == column_lookup.end() ? -1 : it->second;
  }
  for (size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

CsvTable parse_csv(const std::string& input, const std::string& source) {
  std::string_view text(input);
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  // A CR followed by anything but LF: lines ended by CR alone (classic Mac).
  for (size_t cr = text.find('\r'); cr != std::string_view::npos; cr = text.find('\r', cr + 1)) {
    if (cr + 1 < text.size() && text[cr + 1] != '\n') {
      throw InputError(source, 1, "",
                       "CR-only line endings (classic Mac): convert the file to LF or CRLF");
    }
  }
  CsvTable table;
  std::istringstream in{std::string(text)};
  std::string line;
  int line_no = 0;
  bool have_header = false;
  std::map<std::string, int>& metadata_lines = table.metadata_lines;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty()) continue;
    if (t.rfind("\xEF\xBB\xBF", 0) == 0) {
      throw InputError(source, line_no, "",
                       "a UTF-8 byte-order mark inside the file (two files joined?): only the "
                       "file's first bytes may be one");
    }
    if (t[0] == '#') {
      if (have_header) continue;  // comments after the header carry no metadata
      const auto colon = t.find(':');
      if (colon != std::string::npos) {
        const std::string key = trim(t.substr(1, colon - 1));
        const auto [it, inserted] = metadata_lines.emplace(key, line_no);
        if (!inserted) {
          throw InputError(source, line_no, "# " + key,
                           fmt::format("duplicate metadata key (first given on line {}): give "
                                       "each key once",
                                       it->second));
        }
        table.metadata[key] = trim(t.substr(colon + 1));
      }
      continue;
    }
    if (!have_header) {
      table.columns = split(t);
      if (table.columns.size() == 1) {
        const std::string hint = separator_hint(t);
        if (!hint.empty()) throw InputError(source, line_no, "", "one column in the header" + hint);
      }
      for (size_t j = 0; j < table.columns.size(); ++j) {
        if (table.columns[j].empty()) {
          throw InputError(source, line_no, fmt::format("column {}", j + 1), "empty column name");
        }
        if (!table.column_lookup.emplace(table.columns[j], static_cast<int>(j)).second) {
          throw InputError(source, line_no, field_name(table.columns[j]), "duplicate column name");
        }
      }
      have_header = true;
      table.header_line = line_no;
      continue;
    }
    const auto cells = split(t);
    if (cells.size() != table.columns.size()) {
      throw InputError(source, line_no, "",
                       fmt::format("{} fields, expected {} (as in the header){}", cells.size(),
                                   table.columns.size(), separator_hint(t)));
    }
    std::vector<double> row(cells.size());
    for (size_t j = 0; j < cells.size(); ++j) {
      const std::string& c = cells[j];
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(c.data(), c.data() + c.size(), v);
      if (c.empty() || ec != std::errc() || ptr != c.data() + c.size()) {
        throw InputError(source, line_no, field_name(table.columns[j]),
                         fmt::format("{} is not a number{}", quoted(c), separator_hint(c)));
      }
      if (!std::isfinite(v)) {
        throw InputError(source, line_no, field_name(table.columns[j]),
                         fmt::format("{} is not finite", quoted(c)));
      }
      row[j] = v;
    }
    table.rows.push_back(std::move(row));
    table.row_lines.push_back(line_no);
  }
  if (!have_header) throw InputError(source, "", "no header row (the file is empty)");
  return table;
}

CsvTable read_csv_file(const std::string& path) {
  return parse_csv(read_file(path), path);
}

std::string format_csv(const CsvTable& table) {
  std::string out;
  for (const auto& [k, v] : table.metadata) out += fmt::format("# {}: {}\n", k, v);
  for (size_t j = 0; j < table.columns.size(); ++j) {
    if (j) out += ',';
    out += table.columns[j];
  }
  out += '\n';
  for (const auto& row : table.rows) {
    for (size_t j = 0; j < row.size(); ++j) {
      if (j) out += ',';
      out += fmt::format("{}", row[j]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace smc
