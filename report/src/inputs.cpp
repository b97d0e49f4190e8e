#include <fmt/format.h>

#include "sections.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/strict_json.h"

namespace smc::report {

using nlohmann::json;

json read_json(const std::filesystem::path& p) {
  return parse_json_strict(read_file(p.string()), p.string());
}

double num(const json& j, const char* key, double fallback) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

std::vector<double> column(const CsvTable& t, const std::string& name) {
  const int c = t.column_index(name);
  std::vector<double> v;
  if (c < 0) return v;
  v.reserve(t.rows.size());
  for (const auto& r : t.rows) v.push_back(r[static_cast<size_t>(c)]);
  return v;
}

std::vector<std::string> joints_of(const CsvTable& t, const std::string& prefix) {
  std::vector<std::string> j;
  for (const auto& c : t.columns)
    if (c.rfind(prefix, 0) == 0) j.push_back(c.substr(prefix.size()));
  return j;
}

}  // namespace smc::report
