// JSON as every reader of the toolkit takes it: a key given twice in one object is an error
// (nlohmann's default keeps the last one), and every parse failure (syntax, a number that
// overflows a double) is an smc::InputError naming the file and the line.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "smc/common/error.h"

namespace smc {

// Parses `text` read from `source`. Throws smc::InputError(source, LINE, "", reason).
inline nlohmann::json parse_json_strict(const std::string& text, const std::string& source) {
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  const auto callback = [&](int /*depth*/, nlohmann::json::parse_event_t event,
                            nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) keys.emplace_back();
    if (event == E::object_end && !keys.empty()) keys.pop_back();
    if (event == E::key && !keys.empty() && duplicate.empty() &&
        !keys.back().insert(parsed.get<std::string>()).second) {
      duplicate = parsed.get<std::string>();
    }
    return true;
  };
  const auto line_of = [&](std::size_t byte) {
    int line = 1;
    for (std::size_t i = 0; i < byte && i < text.size(); ++i) line += text[i] == '\n';
    return line;
  };
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text, callback);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(source, line_of(e.byte), "", std::string("malformed JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, "", std::string("malformed JSON: ") + e.what());
  }
  if (!duplicate.empty()) {
    throw InputError(source, "",
                     "duplicate key '" + duplicate + "' in one object: give each key once");
  }
  return doc;
}

}  // namespace smc
