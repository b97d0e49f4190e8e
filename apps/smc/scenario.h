// The options every simulation command shares: robot, overrides, plant options and the
// trajectory, and the checks that turn them into a validated scenario.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "smc/plant/plant.h"
#include "smc/plant/trajectory.h"

namespace smc::app {

// The trajectory options `smc simulate`, `smc compare` and `smc deploy` share.
struct TrajectoryArgs {
  std::string trajectory = "multisine";
  double duration_s = 10.0;
  double amplitude_rad = 0.4;
  std::vector<double> frequencies_hz{0.25, 0.6, 1.3};
  double chirp_start_hz = 0.1;
  double chirp_end_hz = 3.0;
  double hold_s = 1.0;
  std::vector<std::string> move_joints;  // empty: all joints move; else the others hold home
};

struct ScenarioArgs {
  std::string robot = "cool3";
  TrajectoryArgs path;
  std::optional<int> kp;
  std::optional<double> vin;
  std::optional<double> payload_scale;
  std::optional<double> firmware_rate_hz;
  plant::PlantOptions plant;
  std::string integrator = "heun";
  bool no_quantize = false;  // --no-quantize: the plant's firmware and readings unrounded
  std::vector<std::string> encoder_offsets;  // --encoder-offset JOINT=RAD (repeatable)
};

// A validated simulation: the robot twice (as described, as simulated), the trajectory and the
// plant options. (tune::Scenario is something else: one drawn perturbation of a tuning batch.)
struct SimulationSetup {
  plant::RobotDescription nominal;  // the robot as described (what model-based controllers know)
  plant::RobotDescription actual;   // with the payload scale applied (what the plant simulates)
  std::unique_ptr<plant::Trajectory> trajectory;
  plant::PlantOptions plant;  // the plant options, integrator included
};

// Registers --trajectory, --duration, --amplitude, --frequencies, --chirp-start, --chirp-end,
// --hold and --move-joints (defaults: what `a` holds).
void add_trajectory_options(CLI::App* sub, TrajectoryArgs& a);

// The trajectory the options describe around the robot's home posture, checked for its joint
// count and against the joint limits: smc::InputError naming the option.
std::unique_ptr<plant::Trajectory> build_trajectory(const TrajectoryArgs& a,
                                                    const plant::RobotDescription& robot);

// Registers the shared options on a subcommand. `default_payload_scale` documents the
// command's default (closed-loop commands simulate an unmodelled +50% payload).
void add_scenario_options(CLI::App* sub, ScenarioArgs& args,
                          const std::string& payload_default_note);

// Loads the robot, applies the overrides, builds and checks the trajectory (joint count,
// joint limits). Throws smc::InputError naming the option.
SimulationSetup build_setup(const ScenarioArgs& args, double default_payload_scale);

}  // namespace smc::app
