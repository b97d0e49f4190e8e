#include "io_options.h"

#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "smc/common/error.h"
#include "smc/common/io_guard.h"

namespace smc::app {
namespace {

struct Marked {
  const CLI::Option* option;
  const std::string* value;
  OutputPath::Kind kind;
  std::string may_replace;
  std::vector<std::string> writes;  // directory outputs: the names written there
};

std::vector<Marked>& marked() {
  static std::vector<Marked> m;
  return m;
}

std::string name_of(const CLI::Option* o) {
  return o->get_name();
}

bool names_existing_path(const std::string& s) {
  struct stat st {};
  return !s.empty() && ::stat(s.c_str(), &st) == 0;
}

void collect(const CLI::App& app, std::vector<InputPath>& inputs,
             std::vector<OutputPath>& outputs) {
  for (const CLI::Option* o : app.get_options()) {
    const Marked* m = nullptr;
    for (const Marked& k : marked()) {
      if (k.option == o) m = &k;
    }
    if (m) {
      outputs.push_back({name_of(o), *m->value, m->kind, m->may_replace, m->writes});
      continue;
    }
    std::vector<std::string> values = o->results();
    if (o->count() == 0) values = {o->get_default_str()};
    for (const std::string& v : values) {
      if (names_existing_path(v)) inputs.push_back({name_of(o), v});
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) collect(*sub, inputs, outputs);
}

// The files a YAML input names: every scalar that is the path of an existing regular file,
// relative to the YAML's folder (or absolute), two levels deep (robot -> identification).
void add_named_files(std::vector<InputPath>& inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::set<std::string> known;
  for (const InputPath& in : inputs) known.insert(fs::weakly_canonical(in.path, ec).string());
  std::vector<std::pair<InputPath, int>> queue;
  for (const InputPath& in : inputs) queue.push_back({in, 0});
  for (size_t q = 0; q < queue.size(); ++q) {
    const auto [in, depth] = queue[q];
    const fs::path p(in.path);
    if (depth >= 2 || !(p.extension() == ".yaml" || p.extension() == ".yml") ||
        !fs::is_regular_file(p, ec) || fs::file_size(p, ec) > (1u << 20)) {
      continue;
    }
    YAML::Node root;
    try {
      root = YAML::LoadFile(in.path);
    } catch (const YAML::Exception&) {
      continue;  // the command's reader reports it
    }
    std::vector<YAML::Node> stack{root};
    size_t visited = 0;
    while (!stack.empty() && ++visited < 10000) {
      const YAML::Node n = stack.back();
      stack.pop_back();
      if (n.IsMap()) {
        for (const auto& kv : n) stack.push_back(kv.second);
      } else if (n.IsSequence()) {
        for (const auto& v : n) stack.push_back(v);
      } else if (n.IsScalar() && !n.Scalar().empty() && n.Scalar().size() < 4096) {
        const fs::path named = fs::path(n.Scalar()).is_absolute() ? fs::path(n.Scalar())
                                                                  : p.parent_path() / n.Scalar();
        if (!fs::is_regular_file(named, ec)) continue;
        if (!known.insert(fs::weakly_canonical(named, ec).string()).second) continue;
        InputPath found{in.what + " (" + n.Scalar() + ", named in " + in.path + ")",
                        named.string()};
        inputs.push_back(found);
        queue.push_back({found, depth + 1});
      }
    }
  }
}

}  // namespace

CLI::Option* output_file(CLI::Option* opt, const std::string& value,
                         const std::string& may_replace) {
  marked().push_back({opt, &value, OutputPath::Kind::kFile, may_replace, {}});
  return opt;
}

CLI::Option* output_dir(CLI::Option* opt, const std::string& value,
                        std::vector<std::string> writes) {
  marked().push_back({opt, &value, OutputPath::Kind::kDirectory, "", std::move(writes)});
  return opt;
}

void check_command_io(const CLI::App& command) {
  std::vector<InputPath> inputs;
  std::vector<OutputPath> outputs;
  collect(command, inputs, outputs);
  add_named_files(inputs);
  check_io(inputs, outputs);
}

// `--torque-off START:END[:JOINT,...]` intervals [s] (simulate, excite, record).
std::vector<plant::TorqueOffInterval> parse_torque_off(const std::vector<std::string>& intervals) {
  std::vector<plant::TorqueOffInterval> out;
  for (const std::string& interval : intervals) {
    const auto colon = interval.find(':');
    const auto joints_at = colon == std::string::npos ? colon : interval.find(':', colon + 1);
    plant::TorqueOffInterval i;
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      size_t used = 0;
      const std::string a = interval.substr(0, colon);
      const std::string b = interval.substr(
          colon + 1, joints_at == std::string::npos ? std::string::npos : joints_at - colon - 1);
      i.start_s = std::stod(a, &used);
      if (used != a.size()) throw std::invalid_argument("start");
      i.end_s = std::stod(b, &used);
      if (used != b.size()) throw std::invalid_argument("end");
    } catch (const std::exception&) {
      throw InputError("--torque-off", "",
                       "'" + interval + "', expected START:END[:JOINT,...] in seconds");
    }
    if (!i.well_formed()) {
      throw InputError("--torque-off", "", "'" + interval + "', expected 0 <= START < END");
    }
    if (joints_at != std::string::npos) {
      const std::string list = interval.substr(joints_at + 1);
      if (!list.empty() && list.back() == ',')
        throw InputError("--torque-off", "", "'" + interval + "': an empty joint name");
      std::stringstream names(list);
      for (std::string name; std::getline(names, name, ',');) {
        if (name.empty())
          throw InputError("--torque-off", "", "'" + interval + "': an empty joint name");
        if (std::find(i.joints.begin(), i.joints.end(), name) != i.joints.end())
          throw InputError("--torque-off", "", "'" + interval + "': joint " + name + " twice");
        i.joints.push_back(name);
      }
      if (i.joints.empty())
        throw InputError("--torque-off", "", "'" + interval + "': no joint after the second ':'");
    }
    out.push_back(std::move(i));
  }
  return out;
}

}  // namespace smc::app
