// Subcommands of the `smc` binary. Each registers its options on the app and returns the
// function that runs it (exit code).
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <string>

#include "io_options.h"
#include "smc/common/error.h"
#include "smc/control/gains_file.h"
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

// The robot a gain file is used on: `robot_option` (--robot) if given, else the file's
// provenance.robot (an unknown one is refused naming the file and that line).
inline plant::RobotDescription gain_file_robot(const control::GainFile& f,
                                               const std::string& robot_option) {
  if (!robot_option.empty()) return plant::load_robot(robot_option);
  if (!f.provenance.count("robot"))
    throw InputError(f.source, "provenance.robot", "no robot named: pass --robot");
  try {
    return plant::load_robot(f.provenance.at("robot"));
  } catch (const InputError& e) {
    const auto line = f.field_lines.find("provenance.robot");
    throw InputError(f.source, line == f.field_lines.end() ? 0 : line->second, "provenance.robot",
                     e.what());
  }
}

}  // namespace smc::app
