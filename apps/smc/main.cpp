// smc: the smc-toolkit command line. Thin front end; the work is in the libraries.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <map>

#include "commands.h"
#include "io_options.h"
#include "smc/common/error.h"

int main(int argc, char** argv) {
  CLI::App app{
      "smc-toolkit: dynamic (torque-level) control for arms whose servos only accept goal "
      "positions.\nThe pipeline: record (or simulate) logs -> identify the servos -> tune gains "
      "on the simulated arm -> deploy over Dynamixel Protocol 2.0 -> report. Run `smc COMMAND "
      "--help` for each command; docs/cli.md has them all."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "smc " SMC_VERSION);
  std::map<CLI::App*, smc::app::Runner> runners;
  auto add = [&](smc::app::Runner (*f)(CLI::App&)) {
    const size_t before = app.get_subcommands({}).size();
    smc::app::Runner r = f(app);
    runners[app.get_subcommands({})[before]] = std::move(r);
  };
  add(&smc::app::add_simulate_command);
  add(&smc::app::add_compare_command);
  add(&smc::app::add_identify_command);
  add(&smc::app::add_tune_command);
  add(&smc::app::add_gains_command);
  add(&smc::app::add_bus_command);
  add(&smc::app::add_deploy_command);
  add(&smc::app::add_excite_command);
  add(&smc::app::add_record_command);
  add(&smc::app::add_calibrate_command);
  add(&smc::app::add_report_command);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& [sub, run] : runners) {
      if (!sub->parsed()) continue;
      smc::app::check_command_io(*sub);  // outputs cannot destroy inputs, devices, each other
      return run();
    }
  } catch (const smc::InputError& e) {
    std::fprintf(stderr, "smc: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "smc: error: %s\n", e.what());
    return 1;
  }
  return 1;
}
