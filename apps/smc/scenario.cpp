#include "scenario.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "commands.h"
#include "smc/common/error.h"
#include "smc/plant/recorder.h"

namespace smc::app {

void add_trajectory_options(CLI::App* sub, TrajectoryArgs& a) {
  sub->add_option("--trajectory", a.trajectory,
                  "multisine | chirp | steps | quintic | a CSV file (t, q_cmd.<joint>...) [rad]")
      ->capture_default_str();
  sub->add_option("--duration", a.duration_s, "Duration [s] (generated trajectories)")
      ->capture_default_str();
  sub->add_option("--amplitude", a.amplitude_rad, "Peak amplitude around the home posture [rad]")
      ->capture_default_str();
  sub->add_option("--frequencies", a.frequencies_hz, "Multi-sine frequencies [Hz]")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--chirp-start", a.chirp_start_hz, "Chirp start frequency [Hz]")
      ->capture_default_str();
  sub->add_option("--chirp-end", a.chirp_end_hz, "Chirp end frequency [Hz]")->capture_default_str();
  sub->add_option("--hold", a.hold_s, "Steps and quintic: time per step or segment [s]")
      ->capture_default_str();
  sub->add_option("--move-joints", a.move_joints,
                  "Generated trajectories move only these joints; the others hold home")
      ->delimiter(',');
}

void add_scenario_options(CLI::App* sub, ScenarioArgs& a, const std::string& payload_default_note) {
  sub->add_option("--robot", a.robot, "Preset (pendulum1, planar2, cool3, arm6) or robot YAML file")
      ->capture_default_str();
  add_trajectory_options(sub, a.path);
  sub->add_option("--kp", a.kp, "Firmware Position P Gain for every servo (raw, 0..16383)");
  sub->add_option("--vin", a.vin, "Supply voltage for every servo [V]");
  sub->add_option("--payload-scale", a.payload_scale,
                  fmt::format("Multiply the simulated payload's mass and inertia (1.5 = +50%); "
                              "controllers keep the nominal model. {}",
                              payload_default_note));
  sub->add_option("--firmware-rate", a.firmware_rate_hz, "Firmware loop rate [Hz]");
  sub->add_option("--substeps", a.plant.substeps_per_tick, "Physics steps per firmware tick")
      ->capture_default_str();
  sub->add_option("--latency", a.plant.bus_latency_s, "Bus latency of readings [s]")
      ->capture_default_str();
  sub->add_option("--position-noise", a.plant.position_noise_rad,
                  "Sensor noise std. dev. before quantisation [rad]")
      ->capture_default_str();
  sub->add_option("--velocity-noise", a.plant.velocity_noise_rad_s,
                  "Velocity noise std. dev. [rad/s]")
      ->capture_default_str();
  sub->add_option("--seed", a.plant.seed, "Noise seed (same seed, same run)")
      ->capture_default_str();
  sub->add_option("--integrator", a.integrator,
                  "heun (2nd order, default) | euler (semi-implicit, Bullet's own scheme)")
      ->capture_default_str();
  sub->add_flag("--encoder-noise-in-firmware", a.plant.encoder_noise_in_firmware,
                "The servos' firmware reads the noisy position the host reads (as a real "
                "servo's does); by default only the host's reading is noisy");
  sub->add_option("--encoder-offset", a.encoder_offsets,
                  "A calibration error: JOINT's encoder reads its angle plus RAD, goals in that "
                  "frame too, the dynamics at the true angle (a horn off its mark; repeatable, "
                  "-0.5..0.5 rad)")
      ->type_name("JOINT=RAD");
  sub->add_flag("--no-quantize", a.no_quantize,
                "Firmware error and readings in real numbers, not whole ticks and velocity units "
                "(a study of quantisation: a real servo rounds)");
}

namespace {

std::unique_ptr<plant::Trajectory> make_trajectory(const TrajectoryArgs& a,
                                                   const plant::RobotDescription& robot) {
  // The options' names on this command line.
  static const std::map<std::string, std::string> kOption = {
      {"duration_s", "--duration"},        {"amplitude_rad", "--amplitude"},
      {"frequencies_hz", "--frequencies"}, {"chirp_start_hz", "--chirp-start"},
      {"chirp_end_hz", "--chirp-end"},     {"hold_s", "--hold"},
      {"move_joints", "--move-joints"},    {"kind", "--trajectory"}};
  const auto option = [](const std::string& field) { return kOption.at(field); };
  if (plant::is_excitation_kind(a.trajectory)) {
    return plant::make_checked_excitation(
        {a.trajectory, a.duration_s, a.amplitude_rad, a.frequencies_hz, a.chirp_start_hz,
         a.chirp_end_hz, a.hold_s, a.move_joints},
        robot.arm, robot.home_rad, option);
  }
  // A CSV path: --duration and --amplitude are checked all the same (as they always were).
  plant::check_excitation_extent(a.duration_s, a.amplitude_rad, option);
  if (!std::filesystem::exists(a.trajectory)) {
    throw InputError(
        "--trajectory", "",
        fmt::format("'{}' is neither multisine, chirp, steps, quintic nor an existing CSV file",
                    a.trajectory));
  }
  std::vector<std::string> names;
  for (const auto& j : robot.arm.joints) names.push_back(j.name);
  return plant::load_csv_trajectory(a.trajectory, names);
}

}  // namespace

SimulationSetup build_setup(const ScenarioArgs& a, double default_payload_scale) {
  SimulationSetup sc;
  sc.plant = a.plant;
  sc.plant.quantize = !a.no_quantize;
  sc.plant.integrator =
      a.integrator == "euler" ? plant::Integrator::kSemiImplicitEuler : plant::Integrator::kHeun;
  sc.nominal = load_robot(a.robot);
  plant::RobotOverrides{a.kp, a.vin, std::nullopt, a.firmware_rate_hz}.apply(sc.nominal);
  sc.actual = sc.nominal;
  plant::RobotOverrides scale;
  scale.payload_scale = a.payload_scale.value_or(default_payload_scale);
  scale.apply(sc.actual);
  if (a.integrator != "heun" && a.integrator != "euler") {
    throw InputError("--integrator", "", "'" + a.integrator + "', expected heun or euler");
  }
  try {
    a.plant.validate();
  } catch (const plant::PlantOptionsError& e) {
    // The option the user typed, for the fields the command line sets.
    static const std::map<std::string, std::string> kOption = {
        {"substeps_per_tick", "--substeps"},
        {"bus_latency_s", "--latency"},
        {"position_noise_rad", "--position-noise"},
        {"velocity_noise_rad_s", "--velocity-noise"},
        {"integrator", "--integrator"}};
    const auto it = kOption.find(e.field);
    throw InputError(it != kOption.end() ? it->second : "options", "", e.why);
  }
  if (!a.encoder_offsets.empty()) {
    const plant::ArmModel& arm = sc.nominal.arm;
    sc.plant.encoder_offset_rad.assign(static_cast<size_t>(arm.dof()), 0.0);
    for (const std::string& item : a.encoder_offsets) {
      const size_t eq = item.find('=');
      if (eq == std::string::npos) {
        throw InputError("--encoder-offset", "", fmt::format("'{}', expected JOINT=RAD", item));
      }
      const std::string name = item.substr(0, eq);
      if (const std::string e = plant::unknown_joint_error(arm, name); !e.empty())
        throw InputError("--encoder-offset", "", fmt::format("'{}': {}", item, e));
      const std::string value = item.substr(eq + 1);
      char* end = nullptr;
      const double x = std::strtod(value.c_str(), &end);
      if (value.empty() || end != value.c_str() + value.size() || !(std::abs(x) <= 0.5)) {
        throw InputError(
            "--encoder-offset", "",
            fmt::format("'{}': '{}' rad, expected a number in -0.5..0.5", item, value));
      }
      sc.plant.encoder_offset_rad[static_cast<size_t>(arm.joint_index(name))] = x;
    }
  }
  sc.trajectory = build_trajectory(a.path, sc.nominal);
  return sc;
}

std::unique_ptr<plant::Trajectory> build_trajectory(const TrajectoryArgs& a,
                                                    const plant::RobotDescription& robot) {
  std::unique_ptr<plant::Trajectory> trajectory = make_trajectory(a, robot);
  plant::check_trajectory_fits(*trajectory, robot.arm, "--trajectory");
  return trajectory;
}

}  // namespace smc::app
