#include "smc/tune/scenario.h"

#include <fmt/format.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace smc::tune {

void ScenarioSpec::validate() const {
  auto bad = [](const char* field, const std::string& why) {
    throw std::invalid_argument(fmt::format("scenarios.{}: {}", field, why));
  };
  if (!(duration_s > 0.0 && duration_s <= 600.0))
    bad("duration_s", fmt::format("{}, expected 0..600 s", duration_s));
  if (!(amplitude_rad >= 0.0 && amplitude_rad <= 3.2))
    bad("amplitude_rad", fmt::format("{}, expected 0..3.2 rad", amplitude_rad));
  if (frequencies_hz.empty()) bad("frequencies_hz", "at least one frequency");
  for (const double f : frequencies_hz) {
    if (!(f > 0.0 && f < 50.0)) bad("frequencies_hz", fmt::format("{} Hz, expected 0 < f < 50", f));
  }
  if (!(frequency_jitter >= 0.0 && frequency_jitter < 1.0))
    bad("frequency_jitter", "expected 0 <= jitter < 1");
  if (!(payload_scale_min >= 0.0 && payload_scale_max >= payload_scale_min))
    bad("payload_scale", "expected 0 <= min <= max");
  if (!(friction_scale_min >= 0.0 && friction_scale_max >= friction_scale_min))
    bad("friction_scale", "expected 0 <= min <= max");
  if (!(torque_constant_rel_std >= 0.0 && torque_constant_rel_std < 0.3))
    bad("torque_constant_rel_std", "expected 0..0.3");
  if (!(resistance_rel_std >= 0.0 && resistance_rel_std < 0.3))
    bad("resistance_rel_std", "expected 0..0.3");
  for (size_t j = 0; j < identified_spread.size(); ++j) {
    const auto& spread = identified_spread[j];
    if (!spread) continue;
    const std::string joint = fmt::format("identified_spread[{}]", j);
    if (!(spread->torque_per_volt_rel_std >= 0.0 && spread->torque_per_volt_rel_std < 0.3))
      bad(joint.c_str(), "torque_per_volt_rel_std: expected 0..0.3");
    if (!(spread->back_emf_damping_rel_std >= 0.0 && spread->back_emf_damping_rel_std < 0.3))
      bad(joint.c_str(), "back_emf_damping_rel_std: expected 0..0.3");
    if (!(std::abs(spread->correlation) <= 1.0)) bad(joint.c_str(), "correlation: expected -1..1");
  }
  if (!(latency_min_s >= 0.0 && latency_max_s >= latency_min_s && latency_max_s <= 0.05))
    bad("latency_s", "expected 0 <= min <= max <= 0.05 s");
  if (!(position_noise_rad >= 0.0 && position_noise_rad < 0.05))
    bad("position_noise_rad", "expected 0..0.05 rad");
}

std::vector<Scenario> draw_scenarios(const ScenarioSpec& spec, int n_joints, int count,
                                     std::uint64_t seed) {
  spec.validate();
  if (!spec.identified_spread.empty() &&
      spec.identified_spread.size() != static_cast<size_t>(n_joints)) {
    throw std::invalid_argument(fmt::format("scenarios.identified_spread: {} entries for {} joints",
                                            spec.identified_spread.size(), n_joints));
  }
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return lo == hi ? lo : std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Scenario> out;
  for (int i = 0; i < count; ++i) {
    Scenario s;
    s.seed = seed * 1000003ull + static_cast<std::uint64_t>(i);
    s.payload_scale = uniform(spec.payload_scale_min, spec.payload_scale_max);
    s.friction_scale = uniform(spec.friction_scale_min, spec.friction_scale_max);
    for (int j = 0; j < n_joints; ++j) {
      const bool joint_draw = !spec.identified_spread.empty() &&
                              spec.identified_spread[static_cast<size_t>(j)].has_value();
      if (!joint_draw) {
        s.torque_constant_scale.push_back(
            std::max(0.5, 1.0 + spec.torque_constant_rel_std * normal(rng)));
        s.resistance_scale.push_back(std::max(0.5, 1.0 + spec.resistance_rel_std * normal(rng)));
        continue;
      }
      // (z_α, z_β) standard bivariate normal with correlation ρ, resampled until both are
      // within ±3σ: with σ/value < 0.3 both scales stay above 0.1, so k_t and R are positive.
      const MotorConstantSpread& m = *spec.identified_spread[static_cast<size_t>(j)];
      const double rho = m.correlation;
      double z_alpha = 0.0, z_beta = 0.0;
      do {
        z_alpha = normal(rng);
        z_beta = rho * z_alpha + std::sqrt(std::max(0.0, 1.0 - rho * rho)) * normal(rng);
      } while (std::abs(z_alpha) > 3.0 || std::abs(z_beta) > 3.0);
      const double alpha_scale = 1.0 + m.torque_per_volt_rel_std * z_alpha;
      const double beta_scale = 1.0 + m.back_emf_damping_rel_std * z_beta;
      s.torque_constant_scale.push_back(beta_scale / alpha_scale);             // k_t = β/α
      s.resistance_scale.push_back(beta_scale / (alpha_scale * alpha_scale));  // R = β/α²
    }
    s.latency_s = uniform(spec.latency_min_s, spec.latency_max_s);
    s.position_noise_rad = spec.position_noise_rad;
    for (const double f : spec.frequencies_hz) {
      s.frequencies_hz.push_back(f *
                                 uniform(1.0 - spec.frequency_jitter, 1.0 + spec.frequency_jitter));
    }
    s.amplitude_rad = spec.amplitude_rad;
    s.duration_s = spec.duration_s;
    out.push_back(s);
  }
  return out;
}

plant::RobotDescription perturbed_robot(const plant::RobotDescription& nominal, const Scenario& s) {
  plant::RobotDescription r = nominal;
  plant::RobotOverrides scale;
  scale.payload_scale = s.payload_scale;
  scale.apply(r);
  for (size_t j = 0; j < r.servos.size(); ++j) {
    plant::MotorParams<double>& m = r.servos[j].servo.motor;
    m.torque_constant_nm_per_a *= s.torque_constant_scale[j];
    m.resistance_ohm *= s.resistance_scale[j];
    m.friction.coulomb_nm *= s.friction_scale;
    m.friction.static_nm *= s.friction_scale;
    m.friction.viscous_nm_s_per_rad *= s.friction_scale;
  }
  return r;
}

plant::PlantOptions scenario_plant_options(const Scenario& s) {
  plant::PlantOptions o;
  o.bus_latency_s = s.latency_s;
  o.position_noise_rad = s.position_noise_rad;
  o.seed = s.seed;
  return o;
}

std::unique_ptr<plant::Trajectory> scenario_trajectory(const plant::RobotDescription& nominal,
                                                       const Scenario& s) {
  const int n = nominal.arm.dof();
  if (s.trajectory == "quintic") {
    // Waypoints home + U(−A, A) per joint, one per segment, from the scenario's seed; the path
    // starts and ends at home.
    std::mt19937_64 rng(s.seed ^ 0x9e3779b97f4a7c15ull);
    std::uniform_real_distribution<double> u(-s.amplitude_rad, s.amplitude_rad);
    const int segments = std::max(2, static_cast<int>(std::lround(s.duration_s / s.segment_s)));
    std::vector<std::vector<double>> points{nominal.home_rad};
    for (int k = 1; k < segments; ++k) {
      std::vector<double> p = nominal.home_rad;
      for (int j = 0; j < n; ++j) p[static_cast<size_t>(j)] += u(rng);
      points.push_back(p);
    }
    points.push_back(nominal.home_rad);
    return plant::make_quintic({points, s.segment_s});
  }
  if (s.trajectory == "steps") {
    return plant::make_steps(
        {nominal.home_rad, std::vector<double>(n, s.amplitude_rad), s.segment_s, s.duration_s});
  }
  return plant::make_multisine({nominal.home_rad, std::vector<double>(n, s.amplitude_rad),
                                s.frequencies_hz, s.duration_s, std::min(0.5, s.duration_s / 4)});
}

void OodSpec::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument("ood." + field + ": " + why);
  };
  if (count < 0 || count > 1000) bad("count", "expected 0..1000");
  if (!(payload_scale >= 0.0 && payload_scale <= 10.0)) bad("payload_scale", "expected 0..10");
  if (!(latency_s >= 0.0 && latency_s <= 0.05)) bad("latency_s", "expected 0..0.05 s");
  if (!(friction_scale >= 0.0 && friction_scale <= 10.0)) bad("friction_scale", "expected 0..10");
  if (!(noise_scale >= 0.0 && noise_scale <= 100.0)) bad("noise_scale", "expected 0..100");
  if (trajectory != "quintic" && trajectory != "steps")
    bad("trajectory", "'" + trajectory + "', expected quintic or steps");
  if (!(segment_s >= 0.1 && segment_s <= 60.0)) bad("segment_s", "expected 0.1..60 s");
}

std::vector<Scenario> draw_ood_scenarios(const ScenarioSpec& spec, const OodSpec& ood, int n_joints,
                                         std::uint64_t seed) {
  ood.validate();
  if (!(spec.position_noise_rad * ood.noise_scale < 0.05)) {
    throw std::invalid_argument(fmt::format(
        "ood.noise_scale: {} × scenarios.position_noise_rad {} = {} rad, expected < 0.05 rad",
        ood.noise_scale, spec.position_noise_rad, spec.position_noise_rad * ood.noise_scale));
  }
  std::vector<Scenario> out = draw_scenarios(spec, n_joints, ood.count, seed);
  for (Scenario& s : out) {
    s.payload_scale = ood.payload_scale;
    s.friction_scale = ood.friction_scale;
    s.latency_s = ood.latency_s;
    s.position_noise_rad = spec.position_noise_rad * ood.noise_scale;
    s.trajectory = ood.trajectory;
    s.segment_s = ood.segment_s;
  }
  return out;
}

}  // namespace smc::tune
