// Tuning scenarios (SPEC §6): trajectories × perturbations of what the controller does not
// know exactly — payload, friction, the servos' motor constants, bus latency, sensor noise.
// Seeded: the same spec and seed give the same scenarios.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "smc/plant/plant.h"
#include "smc/plant/trajectory.h"

namespace smc::tune {

// The identified uncertainty of one servo's motor constants, in the coordinates the fit is
// well conditioned in (SPEC eq. 4): α = k_t/R [N·m/V] and β = B_e = k_t²/R [N·m·s/rad].
struct MotorConstantSpread {
  double torque_per_volt_rel_std = 0.0;   // σ_α / α, 0..0.3
  double back_emf_damping_rel_std = 0.0;  // σ_β / β, 0..0.3
  double correlation = 0.0;               // ρ = corr(α, β), −1..1
};

// Ranges the scenarios are drawn from (uniform unless said otherwise).
struct ScenarioSpec {
  double duration_s = 6.0;     // each scenario's trajectory
  double amplitude_rad = 0.4;  // multi-sine amplitude around home
  std::vector<double> frequencies_hz{0.25, 0.6, 1.3};
  double frequency_jitter = 0.15;  // each frequency × U(1 ± jitter)
  double payload_scale_min = 1.0, payload_scale_max = 1.6;
  double friction_scale_min = 0.7, friction_scale_max = 1.3;
  // Relative standard deviation of k_t and R (normal, independent per servo); an
  // identification result sets it from its own uncertainties.
  double torque_constant_rel_std = 0.03;
  double resistance_rel_std = 0.03;
  // Per joint (empty: none): an identified joint draws α and β jointly, a bivariate normal
  // with these relative deviations and correlation, each coordinate kept within ±3σ
  // (resampled), and takes k_t = β/α, R = β/α² (as scales of its nominal k_t and R) instead of
  // the independent draws above; nullopt: that joint draws independently.
  std::vector<std::optional<MotorConstantSpread>> identified_spread;
  double latency_min_s = 0.002, latency_max_s = 0.004;
  double position_noise_rad = 0.0005;

  void validate() const;  // throws std::invalid_argument naming the field
};

// The out-of-distribution held-out set: conditions outside the training ranges and a
// trajectory class not trained on, scored once after tuning and reported apart from the
// in-distribution held-out set (docs/tune.md, "Out-of-distribution scenarios").
struct OodSpec {
  int count = 8;                       // scenarios; 0: no such set
  double payload_scale = 2.0;          // fixed, beyond the training range
  double latency_s = 0.005;            // [s] fixed
  double friction_scale = 1.6;         // fixed
  double noise_scale = 3.0;            // × the training position noise
  std::string trajectory = "quintic";  // quintic (random waypoints) | steps
  double segment_s = 1.0;              // [s] per quintic segment or step hold

  void validate() const;  // throws std::invalid_argument naming the field
};

// One drawn scenario.
struct Scenario {
  std::uint64_t seed = 0;
  double payload_scale = 1.0;
  double friction_scale = 1.0;
  std::vector<double> torque_constant_scale, resistance_scale;  // per joint
  double latency_s = 0.002;
  double position_noise_rad = 0.0;
  std::vector<double> frequencies_hz;
  double amplitude_rad = 0.4;
  double duration_s = 6.0;
  std::string trajectory = "multisine";  // multisine | quintic | steps
  double segment_s = 1.0;                // quintic segment / step hold [s]
};

// `count` scenarios from `seed` (a training set and a held-out set use different seeds).
// `spec.identified_spread` is empty or has one entry per joint (std::invalid_argument
// otherwise).
std::vector<Scenario> draw_scenarios(const ScenarioSpec& spec, int n_joints, int count,
                                     std::uint64_t seed);

// `ood.count` out-of-distribution scenarios from `seed`: k_t and R drawn as in `spec`, the
// payload, friction and latency fixed at `ood`'s values, the noise scaled (refused at 0.05 rad
// and more), the trajectory of `ood`'s class: a quintic through waypoints drawn from each
// scenario's seed, round(spec.duration_s / segment_s) segments (at least 2) of segment_s each;
// or steps c ± A every segment_s over spec.duration_s, the same for every scenario.
std::vector<Scenario> draw_ood_scenarios(const ScenarioSpec& spec, const OodSpec& ood, int n_joints,
                                         std::uint64_t seed);

// The perturbed robot and plant options of a scenario, and its reference trajectory.
plant::RobotDescription perturbed_robot(const plant::RobotDescription& nominal, const Scenario& s);
plant::PlantOptions scenario_plant_options(const Scenario& s);
std::unique_ptr<plant::Trajectory> scenario_trajectory(const plant::RobotDescription& nominal,
                                                       const Scenario& s);

}  // namespace smc::tune
