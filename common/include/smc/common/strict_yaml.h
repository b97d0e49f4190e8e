// YAML as every reader of the toolkit takes it: a key given twice in one map is an error (not
// "the first one wins", yaml-cpp's behaviour), and a document that expands to more than a
// million nodes (aliases nested into a "billion laughs") or nests deeper than 64 levels (an
// alias inside its own anchor: a cycle) is refused before the readers walk it.
// Header-only: include it only where yaml-cpp is linked.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>
#include <unordered_map>

#include "smc/common/error.h"

namespace smc {

inline constexpr std::size_t kMaxYamlNodes = 1'000'000;
inline constexpr int kMaxYamlDepth = 64;

namespace detail {
inline void check_yaml_node(const YAML::Node& node, const std::string& source,
                            const std::string& path, std::size_t& visited, int depth = 0) {
  if (++visited > kMaxYamlNodes) {
    throw InputError(source, node.Mark().line + 1, path,
                     "more than 1,000,000 YAML nodes (aliases expanding?): refused");
  }
  // An alias inside its own anchor makes a cycle: yaml-cpp builds it, a walk would not end.
  if (depth > kMaxYamlDepth) {
    throw InputError(source, node.Mark().line + 1, "",
                     "nested more than 64 levels deep (an alias inside its own anchor?): refused");
  }
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      check_yaml_node(node[i], source, path + "[" + std::to_string(i) + "]", visited, depth + 1);
    }
  } else if (node.IsMap()) {
    std::unordered_map<std::string, int> lines;  // key -> 1-based line
    for (auto a = node.begin(); a != node.end(); ++a) {
      const std::string key = a->first.IsScalar() ? a->first.Scalar() : std::string("?");
      const std::string child = path.empty() ? key : path + "." + key;
      const int line = a->first.Mark().line + 1;
      if (a->first.IsScalar()) {
        const auto [it, inserted] = lines.emplace(key, line);
        if (!inserted) {
          throw InputError(source, line, child,
                           "duplicate key (first given on line " + std::to_string(it->second) +
                               "): give each key once");
        }
      }
      check_yaml_node(a->second, source, child, visited, depth + 1);
    }
  }
}
}  // namespace detail

// Throws smc::InputError(source, LINE, "path.to.key", ...) for the first repeated key, and for
// a document of more than kMaxYamlNodes nodes.
inline void check_yaml_keys(const YAML::Node& root, const std::string& source) {
  std::size_t visited = 0;
  detail::check_yaml_node(root, source, "", visited);
}

// Runs `read` (a reader walking YAML nodes) with yaml-cpp's own exceptions — a value of the
// wrong type (`bad conversion`), a map where a scalar was expected — turned into
// smc::InputError(source, LINE, "", ...), so that they name the file and line too.
template <typename F>
auto with_yaml_errors(const std::string& source, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const YAML::Exception& e) {
    throw InputError(source, e.mark.is_null() ? 0 : e.mark.line + 1, "",
                     "a value of the wrong type or shape (" + e.msg + ")");
  }
}

// YAML::Load with its errors as smc::InputError(source, LINE, "", "malformed YAML: ..."), then
// check_yaml_keys.
inline YAML::Node load_yaml_strict(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
  check_yaml_keys(root, source);
  return root;
}

}  // namespace smc
