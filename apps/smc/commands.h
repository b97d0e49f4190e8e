// Subcommands of the `smc` binary. Each registers its options on the app and returns the
// function that runs it (exit code).
#pragma once

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <set>
#include <string>

#include "io_options.h"
#include "smc/common/error.h"
#include "smc/control/gains_file.h"
#include "smc/identify/log_io.h"
#include "smc/plant/robot_description.h"

namespace smc::app {

using Runner = std::function<int()>;

Runner add_simulate_command(CLI::App& app);
Runner add_compare_command(CLI::App& app);
Runner add_identify_command(CLI::App& app);
Runner add_tune_command(CLI::App& app);
Runner add_gains_command(CLI::App& app);
Runner add_bus_command(CLI::App& app);
Runner add_deploy_command(CLI::App& app);
Runner add_record_command(CLI::App& app);
Runner add_calibrate_command(CLI::App& app);
Runner add_report_command(CLI::App& app);
Runner add_excite_command(CLI::App& app);

// Prints on stderr, once per robot, what its URDF says that the toolkit does not simulate
// (plant::ArmModel::notes: <dynamics>, <transmission>, ...).
inline void print_robot_notes(const plant::RobotDescription& robot) {
  static std::set<std::string> printed;
  if (!printed.insert(robot.source).second) return;
  for (const std::string& note : robot.arm.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
}

// plant::load_robot, and its notes printed.
inline plant::RobotDescription load_robot(const std::string& name_or_path) {
  plant::RobotDescription robot = plant::load_robot(name_or_path);
  print_robot_notes(robot);
  return robot;
}

// identify::read_log, then identify::resample to `period_s`, printing on stderr what the
// resampling did ("<command>: <path>: ...", unless `quiet`) and the metadata keys the toolkit
// does not know. `coarser_option` (excite's --sample-period): when the log was recorded
// coarser than `period_s`, the note adds that its interpolated samples count as readings.
inline plant::ServoLog read_resampled_log(const std::string& path, double period_s,
                                          const char* command, bool quiet,
                                          const char* coarser_option = nullptr) {
  const plant::ServoLog raw = identify::read_log(path);
  const std::string note = identify::describe_resampling(raw, period_s);
  if (!note.empty() && !quiet) {
    const double mean_s = identify::mean_sample_period_s(raw);
    const std::string coarser =
        coarser_option != nullptr && mean_s > 1.01 * period_s
            ? fmt::format(
                  " (its interpolated samples count as readings, so it weighs more than "
                  "it informs: {} {:g} scores it as recorded)",
                  coarser_option, mean_s)
            : std::string();
    std::fprintf(stderr, "%s: %s: %s%s\n", command, path.c_str(), note.c_str(), coarser.c_str());
  }
  for (const std::string& n : identify::unknown_metadata_notes(raw, path))
    std::fprintf(stderr, "note: %s\n", n.c_str());
  return identify::resample(raw, period_s, path);
}

// The robot a gain file is used on: `robot_option` (--robot) if given, else the file's
// provenance.robot (an unknown one is refused naming the file and that line).
inline plant::RobotDescription gain_file_robot(const control::GainFile& f,
                                               const std::string& robot_option) {
  if (!robot_option.empty()) return load_robot(robot_option);
  if (!f.provenance.count("robot"))
    throw InputError(f.source, "provenance.robot", "no robot named: pass --robot");
  try {
    return load_robot(f.provenance.at("robot"));
  } catch (const InputError& e) {
    const auto line = f.field_lines.find("provenance.robot");
    throw InputError(f.source, line == f.field_lines.end() ? 0 : line->second, "provenance.robot",
                     e.what());
  }
}

}  // namespace smc::app
