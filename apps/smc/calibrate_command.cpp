// `smc calibrate`: measure each joint's zero_ticks with the arm held at home, torque off, and
// write the robot file with them.
#include <fmt/format.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "commands.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/deploy/calibrate.h"
#include "smc/deploy/servo_bus.h"

namespace smc::app {
namespace {

namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string port;
  int baud = 1000000;
  std::string robot;
  std::string out;
  bool yes = false;
};

// The URDF path of the robot file `yaml_path`, resolved as load_robot_file does.
fs::path urdf_of(const std::string& yaml_path, const std::string& urdf_field) {
  fs::path p(urdf_field);
  return p.is_relative() ? fs::path(yaml_path).parent_path() / p : p;
}

int run_calibrate_command(const CalibrateArgs& a) {
  // Everything is checked before the bus is touched.
  deploy::validate_port_options(a.port, a.baud);
  if (plant::preset_files(a.robot) && !fs::exists(a.robot)) {
    throw InputError("--robot", "",
                     fmt::format("'{0}' is a preset: it has no file to rewrite. Copy its two "
                                 "files (plant/robots/{0}.yaml and {0}.urdf in the source "
                                 "tree) into a directory of your own and calibrate the copy: "
                                 "smc calibrate --robot DIR/{0}.yaml --out DIR/{0}.yaml ...",
                                 a.robot));
  }
  if (!fs::exists(a.robot)) {
    throw InputError("--robot", "", "'" + a.robot + "': no such robot YAML file");
  }
  if (!fs::is_regular_file(a.robot)) {
    throw InputError("--robot", "", "'" + a.robot + "' is not a file (expected a robot YAML)");
  }
  if (a.out.empty()) throw InputError("--out", "", "no output file");
  const std::string text = read_file(a.robot);
  const plant::RobotDescription robot = plant::load_robot_file(a.robot);
  print_robot_notes(robot);
  deploy::check_baud_of_servos(robot, a.baud);
  // The rewritten file keeps its `urdf:` line, which must find the same URDF from OUT.
  const std::string urdf_field = YAML::Load(text)["urdf"].as<std::string>();
  const fs::path urdf_from_robot = urdf_of(a.robot, urdf_field);
  const fs::path urdf_from_out = urdf_of(a.out, urdf_field);
  if (!fs::exists(urdf_from_out) || !fs::equivalent(urdf_from_robot, urdf_from_out)) {
    throw InputError(
        "--out", "",
        fmt::format("{}: its `urdf: {}` would point at {} instead of {}: write --out "
                    "in the directory of --robot, or copy the URDF beside it",
                    a.out, urdf_field, urdf_from_out.string(), urdf_from_robot.string()));
  }
  // A dry run of the edit: a file it cannot edit is refused before torque goes off.
  std::vector<std::pair<std::string, int>> current;
  for (const plant::JointServo& s : robot.servos) current.emplace_back(s.joint_name, s.zero_ticks);
  deploy::set_zero_ticks(text, a.robot, current);

  std::string ids, home;
  for (int j = 0; j < robot.arm.dof(); ++j) {
    ids += fmt::format("{}{}", j == 0 ? "" : ", ", robot.servos[j].bus_id);
    home +=
        fmt::format("{}{} {:g}", j == 0 ? "" : ", ", robot.arm.joints[j].name, robot.home_rad[j]);
  }
  std::printf(
      "calibrate: %s on %s at %d bps\n"
      "torque will be switched OFF on servos %s: support the arm.\n"
      "Hold it still at its home posture (home_rad: %s rad) while the positions are read; "
      "torque stays off afterwards.\n",
      a.robot.c_str(), a.port.c_str(), a.baud, ids.c_str(), home.c_str());
  if (!a.yes) {
    if (!::isatty(STDIN_FILENO)) {
      throw InputError("--yes", "",
                       "stdin is not a terminal, so nobody can confirm that the arm is "
                       "supported: pass --yes");
    }
    std::printf("Press Enter when the arm is supported and at home (Ctrl-C cancels): ");
    std::fflush(stdout);
    std::string line;
    if (!std::getline(std::cin, line)) {
      std::fprintf(stderr, "smc: calibrate: cancelled, nothing was switched or written\n");
      return 2;
    }
  }
  deploy::CalibrationReading reading;
  try {
    reading = deploy::read_calibration(a.port, a.baud, robot);
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "smc: error: %s\n", e.what());
    return 2;
  }
  std::printf("%-12s %4s %13s %7s %18s %14s %10s\n", "joint", "ID", "present ticks", "spread",
              "zero_ticks old→new", "old reading", "home");
  for (const deploy::JointCalibration& c : reading.joints) {
    std::printf("%-12s %4d %13d %7d %8d → %-7d %10.4f rad %6.4f rad%s\n", c.joint.c_str(), c.bus_id,
                c.present_ticks, c.spread_ticks, c.old_zero_ticks, c.zero_ticks, c.old_reading_rad,
                c.home_rad, c.direction < 0 ? "  (direction -1)" : "");
  }
  // In position mode (Operating Mode 3) the firmware keeps goals within Min/Max Position Limit,
  // factory 0..ticks_per_turn-1: a joint range that maps beyond is worth knowing about.
  for (int j = 0; j < robot.arm.dof(); ++j) {
    const plant::ArmJoint& joint = robot.arm.joints[j];
    if (!std::isfinite(joint.lower_rad) || !std::isfinite(joint.upper_rad)) continue;
    plant::JointServo calibrated = robot.servos[j];
    calibrated.zero_ticks = reading.joints[j].zero_ticks;
    const auto lo =
        std::min(calibrated.ticks_of(joint.lower_rad), calibrated.ticks_of(joint.upper_rad));
    const auto hi =
        std::max(calibrated.ticks_of(joint.lower_rad), calibrated.ticks_of(joint.upper_rad));
    if (lo < 0 || hi >= calibrated.servo.ticks_per_turn) {
      std::printf(
          "note: %s's limits [%g, %g] rad are ticks %lld..%lld, beyond 0..%d: in position mode "
          "the firmware's Min/Max Position Limit (factory 0..%d) clamps goals there\n",
          joint.name.c_str(), joint.lower_rad, joint.upper_rad, static_cast<long long>(lo),
          static_cast<long long>(hi), calibrated.servo.ticks_per_turn - 1,
          calibrated.servo.ticks_per_turn - 1);
    }
  }
  const std::string edited = deploy::set_zero_ticks(text, a.robot, reading.zero_ticks_by_joint());
  write_file_atomic(a.out, edited);
  std::printf("written: %s (zero_ticks of %zu joints); torque is off on every servo\n",
              a.out.c_str(), reading.joints.size());
  return 0;
}

}  // namespace

Runner add_calibrate_command(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Measure each joint's zero_ticks (the tick its servo reads at 0 rad): torque is switched "
      "OFF on every servo, you hold the arm still at the robot file's home posture (home_rad), "
      "the present positions are read, and --out gets the robot file with "
      "zero_ticks = present - direction * home / rad_per_tick per joint (comments and every "
      "other field unchanged). direction comes from the robot file: set `direction: -1` for a "
      "servo mounted mirrored before calibrating. Torque is never switched on. See "
      "docs/robot-files.md, \"Calibrating\".");
  sub->add_option("--port", args->port,
                  "Serial port (or a virtual-bus link), locked while it is used: a second master "
                  "on it is refused")
      ->required();
  sub->add_option("--baud", args->baud,
                  "The servos' Baud Rate [bps]: 9600, 57600, 115200, 1000000, 2000000, 3000000, "
                  "4000000 or 4500000 (the X series' eight)")
      ->capture_default_str();
  sub->add_option("--robot", args->robot, "Robot YAML file to calibrate (not a preset)")
      ->required();
  output_file(sub->add_option("--out", args->out, "Output robot YAML (may be --robot itself)"),
              args->out, "--robot")
      ->required();
  sub->add_flag("--yes", args->yes,
                "Do not ask for Enter before switching torque off (needed when stdin is not a "
                "terminal)");
  return [args] { return run_calibrate_command(*args); };
}

}  // namespace smc::app
