// Numeric CSV tables with a header row and optional leading "# key: value" metadata lines
// (the log format of SPEC §7).
#pragma once

#include <map>
#include <string>
#include <unordered_map>
#include <vector>

namespace smc {

struct CsvTable {
  std::map<std::string, std::string> metadata;         // from leading "# key: value" lines
  std::map<std::string, int> metadata_lines;           // 1-based line of each metadata key
  int header_line = 1;                                 // 1-based line of the header row
  std::vector<std::string> columns;                    // header names, in file order
  std::vector<std::vector<double>> rows;               // rows[i][j]: value of columns[j]
  std::vector<int> row_lines;                          // 1-based file line of each row
  std::unordered_map<std::string, int> column_lookup;  // name -> index (parse_csv fills it)

  // Index of a column, or -1 when absent (constant time on a parsed table).
  int column_index(const std::string& name) const;
};

// Parses CSV text, in time linear in its size. Every cell must be a finite number; a malformed
// row throws smc::InputError naming `source`, the line and the column. One rule for every
// reader: a UTF-8 byte-order mark at the start is skipped; LF and CRLF line endings are read,
// CR-only ones are refused as such; a header or row separated by ';' or tabs, or with decimal
// commas, is refused naming that cause; a key given twice in the "# key: value" lines is
// refused; cells are quoted in messages cut to 40 characters.
CsvTable parse_csv(const std::string& text, const std::string& source);

// Reads and parses a CSV file (errors name the file).
CsvTable read_csv_file(const std::string& path);

// Serialises a table (metadata first, then header and rows; numbers in their shortest form
// that reads back exactly).
std::string format_csv(const CsvTable& table);

}  // namespace smc
