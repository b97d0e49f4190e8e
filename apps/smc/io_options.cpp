#include "io_options.h"

#include <sys/stat.h>

#include <filesystem>
#include <vector>

#include "smc/common/io_guard.h"

namespace smc::app {
namespace {

struct Marked {
  const CLI::Option* option;
  const std::string* value;
  OutputPath::Kind kind;
  std::string may_replace;
  std::vector<std::string> files;  // directory outputs: the fixed names written there
};

std::vector<Marked>& marked() {
  static std::vector<Marked> m;
  return m;
}

std::string name_of(const CLI::Option* o) { return o->get_name(); }

bool names_existing_path(const std::string& s) {
  struct stat st{};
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
      outputs.push_back({name_of(o), *m->value, m->kind, m->may_replace});
      if (!m->value->empty()) {
        for (const std::string& f : m->files) {
          outputs.push_back({name_of(o) + " (" + f + " in it)",
                             (std::filesystem::path(*m->value) / f).string(),
                             OutputPath::Kind::kFile, ""});
        }
      }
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

}  // namespace

CLI::Option* output_file(CLI::Option* opt, const std::string& value,
                         const std::string& may_replace) {
  marked().push_back({opt, &value, OutputPath::Kind::kFile, may_replace, {}});
  return opt;
}

CLI::Option* output_dir(CLI::Option* opt, const std::string& value,
                        std::vector<std::string> files) {
  marked().push_back({opt, &value, OutputPath::Kind::kDirectory, "", std::move(files)});
  return opt;
}

void check_command_io(const CLI::App& command) {
  std::vector<InputPath> inputs;
  std::vector<OutputPath> outputs;
  collect(command, inputs, outputs);
  check_io(inputs, outputs);
}

}  // namespace smc::app
