// Which options name outputs, so that main() can run smc::check_io (common/io_guard.h) on the
// parsed command before it computes or writes anything. Every other option value (and every
// positional) that names an existing file or directory is taken as one of the command's
// inputs: an output cannot replace it, whatever option brought it in.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "smc/plant/recorder.h"

namespace smc::app {

// `opt` (bound to `value`) names a file the command writes. `may_replace`: the name of an
// input option ("--robot", "file") the command edits in place on purpose.
CLI::Option* output_file(CLI::Option* opt, const std::string& value,
                         const std::string& may_replace = "");
// `opt` (bound to `value`) names a directory the command writes files into; `writes`: the
// names it writes there, as fnmatch(3) patterns (OutputPath::writes: `--out D --json
// D/identification.yaml` would have one overwrite the other).
CLI::Option* output_dir(CLI::Option* opt, const std::string& value,
                        std::vector<std::string> writes = {});

// Runs smc::check_io on `command` (the parsed subcommand, and its parsed subcommands): its
// outputs as marked above, its inputs as every other given or default option value that names
// an existing path, and every file a YAML input names (a robot's `urdf:` and
// `identification:`, a batch's `robot:` and `identification:`, relative to that YAML's folder,
// two levels deep). Throws smc::InputError naming the option.
void check_command_io(const CLI::App& command);

// `--torque-off START:END[:JOINT,...]` intervals [s] (simulate, excite, record): every joint's
// torque, or the named joints' (checked against the arm where it is known); smc::InputError
// naming the option.
std::vector<plant::TorqueOffInterval> parse_torque_off(const std::vector<std::string>& intervals);

}  // namespace smc::app
