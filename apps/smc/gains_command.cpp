// `smc gains check|stamp`: validate a gain file against its robot, or re-stamp the checksum of
// a hand-edited one.
#include <cstdio>

#include "commands.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/control/gain_screen.h"
#include "smc/control/gains_file.h"

namespace smc::app {
namespace {

struct GainsArgs {
  std::string file;
  std::string robot;
  bool no_screen = false;
};

int run_gains_check(const GainsArgs& a) {
  const control::GainFile f = control::load_gain_file(a.file);
  if (!f.has_checksum) {
    throw InputError(a.file, "checksum",
                     "no checksum line (a truncated copy? files written by `smc tune` end with "
                     "one; after writing a file by hand, add it with `smc gains stamp`)");
  }
  const plant::RobotDescription robot = gain_file_robot(f, a.robot);
  control::check_gain_file(f, robot);
  if (!control::check_gain_file_inputs(f, robot)) {
    std::fprintf(stderr,
                 "smc: note: %s has no provenance.robot_hash (tuned before robot hashes were "
                 "recorded): whether %s changed since tuning is not checked\n",
                 a.file.c_str(), robot.source.c_str());
  }
  std::printf(
      "gains check: %s is valid: %s for %s (%zu joints), control period %.4g s, checksum OK\n",
      a.file.c_str(), f.controller.c_str(), robot.name.c_str(), robot.arm.joints.size(),
      f.control_period_s);
  if (a.no_screen) return 0;
  const control::GainScreenLimits limits;
  const control::GainScreen screen = control::screen_gains(f, robot, limits);
  std::printf("gains check: closed-loop screen on %s's nominal model, %.0f s multi-sine: %s\n",
              robot.name.c_str(), limits.duration_s, screen.describe(limits).c_str());
  if (!screen.passed) {
    const std::string why = screen.failure_text();
    throw InputError(a.file, "gains",
                     "fails the closed-loop screen: " + why +
                         " (every gain is within its range, but together they are not stable "
                         "on this robot; `smc deploy` refuses the file)");
  }
  return 0;
}

int run_gains_stamp(const GainsArgs& a) {
  const std::string stamped = control::restamp_gain_file(read_file(a.file));
  // Only a file that would then pass `gains check` (but its screen) is stamped: every field,
  // its range and SPEC §4's constraints against the robot.
  const control::GainFile f = control::parse_gain_file(stamped, a.file);
  control::check_gain_file(f, gain_file_robot(f, a.robot));
  write_file_atomic(a.file, stamped);
  std::printf("gains stamp: %s: checksum %s\n", a.file.c_str(),
              control::gain_file_checksum(stamped).c_str());
  return 0;
}

}  // namespace

Runner add_gains_command(CLI::App& app) {
  auto args = std::make_shared<GainsArgs>();
  CLI::App* sub = app.add_subcommand("gains", "Check or re-stamp a gain file");
  sub->require_subcommand(1);
  CLI::App* check = sub->add_subcommand(
      "check",
      "Validate every field, the checksum and SPEC §4's constraints against the robot, then "
      "screen the gains in closed loop on the robot's nominal model");
  check->add_option("file", args->file, "Gain file")->required();
  check->add_option("--robot", args->robot, "Robot (default: the file's provenance.robot)");
  check->add_flag("--no-screen", args->no_screen,
                  "Skip the closed-loop screen (a 5 s run on the robot's nominal model that "
                  "fails gains that saturate the PWM or swing the goal)");
  CLI::App* stamp = sub->add_subcommand(
      "stamp", "Recompute the checksum of a deliberately hand-edited gain file");
  output_file(stamp->add_option("file", args->file, "Gain file"), args->file, "file")->required();
  stamp->add_option("--robot", args->robot,
                    "Robot to validate against (default: the file's provenance.robot)");
  return
      [args, check] { return check->parsed() ? run_gains_check(*args) : run_gains_stamp(*args); };
}

}  // namespace smc::app
