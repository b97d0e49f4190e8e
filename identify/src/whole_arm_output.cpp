// The whole-arm fit's outputs (smc/identify/whole_arm.h): one identification file per joint,
// the arm's summary (payload, read delay, identifiability, scores) and the terminal text.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "smc/identify/whole_arm.h"

namespace smc::identify {
namespace {

Estimate estimate(const std::string& name, const std::string& unit, double value, double stddev,
                  bool lower_bound_zero = false) {
  Estimate e;
  e.name = name;
  e.unit = unit;
  e.value = value;
  if (lower_bound_zero && value <= 1e-12) {
    e.at_bound = "lower";
  } else {
    e.stddev = std::isfinite(stddev) ? stddev : 0.0;
  }
  return e;
}

// The robot file's zero_ticks that a fitted encoder offset δ asks for: the joint's angle is its
// reading less δ, direction · (ticks − zero) · rad_per_tick − δ, so the zero moves by
// direction · δ / rad_per_tick ticks (rounded: the file holds whole ticks).
long corrected_zero_ticks(const plant::JointServo& js, const WholeArmServo& s) {
  return js.zero_ticks +
         std::lround(js.direction * s.position_offset_rad / js.servo.rad_per_tick());
}

// An offset worth setting the robot file's zero_ticks by: three of its deviations from 0 (the
// score test's hints use the same three).
bool offset_worth_setting(const WholeArmServo& s) {
  return std::abs(s.position_offset_rad) >= 3.0 * s.position_offset_stddev_rad;
}

double mean(const std::vector<WholeArmTrace>& logs, size_t joint) {
  if (logs.empty()) return 0.0;
  double s = 0.0;
  for (const WholeArmTrace& t : logs) s += t.mae_rad[joint];
  return s / static_cast<double>(logs.size());
}

}  // namespace

std::vector<IdentificationFile> whole_arm_identification_files(
    const WholeArmFit& fit, const plant::RobotDescription& robot,
    const std::vector<WholeArmTrace>& train, const std::vector<WholeArmTrace>& holdout,
    const std::string& logs_hash, const std::string& tool) {
  std::vector<IdentificationFile> files;
  for (size_t j = 0; j < fit.servos.size(); ++j) {
    const WholeArmServo& s = fit.servos[j];
    const plant::ServoModel& servo = robot.servos[j].servo;
    IdentificationFile f;
    f.model = ServoModelKind::kStribeck;
    f.joint = s.joint;
    f.parameters = {
        estimate("torque_constant_nm_per_a", "N·m/A", s.torque_constant_nm_per_a(),
                 s.torque_constant_stddev()),
        estimate("resistance_ohm", "Ω", s.resistance_ohm(), s.resistance_stddev()),
        estimate("armature_kg_m2", "kg·m²", s.armature_kg_m2, s.stddev[2], true),
        estimate("coulomb_nm", "N·m", s.coulomb_nm, s.stddev[3], true),
        estimate("static_nm", "N·m", s.coulomb_nm + s.static_excess_nm, s.static_stddev()),
        estimate("stribeck_velocity_rad_s", "rad/s", s.stribeck_velocity_rad_s, 0.0),
        estimate("viscous_nm_s_per_rad", "N·m·s/rad", s.viscous_nm_s_per_rad, s.stddev[6], true),
        estimate("read_delay_s", "s", fit.read_delay_s, fit.read_delay_stddev_s, true),
    };
    f.parameters[5].at_bound = "held";
    if (s.static_excess_nm <= 1e-12)
      f.parameters[4] = estimate("static_nm", "N·m", s.coulomb_nm, 0.0);
    if (fit.position_offsets_fitted) {
      f.parameters.push_back(estimate("position_offset_rad", "rad", s.position_offset_rad,
                                      s.position_offset_stddev_rad));
      if (!s.position_offset_fitted) f.parameters.back().at_bound = "held";
    }
    DerivedConstants d;
    d.back_emf_damping_nm_s_per_rad = {s.beta_nm_s_per_rad, s.stddev[1]};
    d.torque_per_volt_nm_per_v = {s.alpha_nm_per_v, s.stddev[0]};
    d.torque_per_volt_back_emf_correlation = s.alpha_beta_correlation();
    // SPEC eq. (4) per training gain, with the fitted k_t and R (K_s ∝ α: σ scales with α's).
    plant::ServoModel fitted = servo;
    fitted.motor.torque_constant_nm_per_a = s.torque_constant_nm_per_a();
    fitted.motor.resistance_ohm = s.resistance_ohm();
    std::set<double> seen;
    for (const WholeArmTrace& t : train) {
      if (!seen.insert(t.kp[j]).second) continue;
      fitted.firmware.p_gain_raw = static_cast<int>(std::lround(t.kp[j]));
      fitted.supply_voltage_v = t.vin_v[j];
      const double k_s = plant::stiffness_nm_per_rad(fitted);
      d.stiffness_nm_per_rad.push_back(
          {t.kp[j], t.vin_v[j], k_s, k_s * s.stddev[0] / s.alpha_nm_per_v});
    }
    f.derived = d;
    f.train_mae_rad = mean(train, j);
    f.holdout_mae_rad = mean(holdout, j);
    f.cost = fit.final_cost;
    f.covariance_inflation = fit.covariance_inflation;
    f.bootstrap_replicas = fit.bootstrap_replicas;
    f.simulated_deviation_replicas = fit.simulated_deviation_replicas;
    f.iterations = fit.iterations;
    f.fit_time_s = fit.fit_time_s;
    for (const auto* set : {&train, &holdout}) {
      for (const WholeArmTrace& t : *set) {
        f.logs.push_back({t.name, set == &train ? "train" : "holdout", t.mae_rad[j],
                          t.lag1_autocorrelation[j], t.rms_rad[j]});
      }
    }
    f.logs_hash = logs_hash;
    f.tool = tool;
    files.push_back(std::move(f));
  }
  return files;
}

std::string format_whole_arm_summary(const WholeArmFit& fit, const plant::RobotDescription& robot,
                                     const std::vector<WholeArmTrace>& train,
                                     const std::vector<WholeArmTrace>& holdout,
                                     const std::vector<std::string>& joint_files,
                                     const std::string& logs_hash, const std::string& tool) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "schema" << YAML::Value << "smc-whole-arm/1";
  y << YAML::Key << "robot" << YAML::Value << robot.source;
  y << YAML::Key << "joints" << YAML::Value << YAML::BeginMap;
  for (size_t j = 0; j < fit.servos.size(); ++j) {
    const WholeArmServo& s = fit.servos[j];
    y << YAML::Key << s.joint << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
      << "identification" << YAML::Value << joint_files[j];
    if (fit.position_offsets_fitted) {
      y << YAML::Key << "position_offset_rad" << YAML::Value << YAML::Flow << YAML::BeginMap
        << YAML::Key << "value" << YAML::Value << s.position_offset_rad;
      if (s.position_offset_fitted) {
        y << YAML::Key << "stddev" << YAML::Value << s.position_offset_stddev_rad;
        // A zero_ticks to set only for an offset three deviations from 0, as the text says.
        const plant::JointServo& js = robot.servos[j];
        if (offset_worth_setting(s))
          y << YAML::Key << "zero_ticks" << YAML::Value << corrected_zero_ticks(js, s);
        else
          y << YAML::Key << "within_three_deviations_of_0" << YAML::Value << true;
      } else {
        y << YAML::Key << "held" << YAML::Value << true;
      }
      y << YAML::EndMap;
    }
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  if (fit.payload_fitted) {
    y << YAML::Key << "payload" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "joint" << YAML::Value
      << robot.arm.joints[static_cast<size_t>(robot.payload->joint_index)].name;
    y << YAML::Key << "mass_kg" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
      << "value" << YAML::Value << fit.payload_mass_kg << YAML::Key << "stddev" << YAML::Value
      << fit.payload_mass_stddev_kg << YAML::EndMap;
    y << YAML::Key << "com_m" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "value"
      << YAML::Value << YAML::Flow
      << std::vector<double>(fit.payload_com_m.begin(), fit.payload_com_m.end()) << YAML::Key
      << "stddev" << YAML::Value << YAML::Flow
      << std::vector<double>(fit.payload_com_stddev_m.begin(), fit.payload_com_stddev_m.end())
      << YAML::EndMap;
    y << YAML::EndMap;
  }
  y << YAML::Key << "read_delay_s" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
    << "value" << YAML::Value << fit.read_delay_s << YAML::Key << "stddev" << YAML::Value
    << fit.read_delay_stddev_s << YAML::EndMap;
  y << YAML::Key << "ticks" << YAML::Value << tick_model_name(fit.ticks);
  // 0: the readings compared as continuous positions (docs/formats.md)
  y << YAML::Key << "reading_noise_rad" << YAML::Value << fit.reading_noise_rad;
  if (fit.reading_noise_fitted) {
    y << YAML::Key << "reading_noise_fitted" << YAML::Value << true;
    y << YAML::Key << "reading_noise_stddev_rad" << YAML::Value << fit.reading_noise_stddev_rad;
    if (!fit.reading_noise_at_bound.empty())
      y << YAML::Key << "reading_noise_at_bound" << YAML::Value << fit.reading_noise_at_bound;
  }
  if (fit.prior_relative_spread > 0.0) {
    y << YAML::Key << "priors" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
      << "relative_spread" << YAML::Value << fit.prior_relative_spread << YAML::Key << "noise_rad"
      << YAML::Value << fit.prior_noise_rad << YAML::EndMap;
  }
  y << YAML::Key << "identifiability" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "information_rank" << YAML::Value << fit.information_rank;
  y << YAML::Key << "free_parameters" << YAML::Value << fit.information_columns;
  y << YAML::Key << "relative_condition_number" << YAML::Value << fit.relative_condition_number;
  if (const auto weak = weak_parameters(fit); !weak.empty()) {  // WholeArmWeakParameter
    y << YAML::Key << "weakly_determined" << YAML::Value << YAML::BeginSeq;
    for (const WholeArmWeakParameter& w : weak) {
      y << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << w.name << YAML::Key
        << "value" << YAML::Value << w.value << YAML::Key << "stddev" << YAML::Value << w.stddev
        << YAML::Key << "over_bound" << YAML::Value << w.relative;
      if (!w.partner.empty()) {
        y << YAML::Key << "trades_with" << YAML::Value << w.partner << YAML::Key << "correlation"
          << YAML::Value << w.correlation;
      }
      y << YAML::EndMap;
    }
    y << YAML::EndSeq;
  }
  if (!fit.offset_hints.empty()) {  // WholeArmOffsetHint: refit with --fit-offsets
    y << YAML::Key << "offsets_asked_for_rad" << YAML::Value << YAML::BeginMap;
    for (const WholeArmOffsetHint& h : fit.offset_hints) {
      y << YAML::Key << fit.servos[static_cast<size_t>(h.joint)].joint << YAML::Value << YAML::Flow
        << YAML::BeginMap << YAML::Key << "step" << YAML::Value << h.step_rad << YAML::Key
        << "stddev" << YAML::Value << h.step_stddev_rad << YAML::EndMap;
    }
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  y << YAML::Key << "metrics" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "residual_rms_rad" << YAML::Value << fit.residual_rms_rad;
  y << YAML::Key << "covariance_inflation" << YAML::Value << fit.covariance_inflation;
  if (fit.deviation_window_s > 0.0) {
    y << YAML::Key << "deviation_window_s" << YAML::Value << fit.deviation_window_s;
  }
  if (fit.simulated_deviation_replicas > 0) {
    y << YAML::Key << "simulated_deviation_replicas" << YAML::Value
      << fit.simulated_deviation_replicas;
  }
  if (fit.simulated_residual_rms_rad > 0.0) {
    y << YAML::Key << "simulated_residual_rms_rad" << YAML::Value << fit.simulated_residual_rms_rad;
    y << YAML::Key << "simulated_covariance_inflation" << YAML::Value
      << fit.simulated_covariance_inflation;
  }
  if (fit.simulated_deviations_declined()) {
    y << YAML::Key << "simulated_deviations_declined" << YAML::Value << true;
    y << YAML::Key << "simulated_declined_because" << YAML::Value << fit.simulated_declined_because;
  }
  y << YAML::Key << "cost" << YAML::Value << fit.final_cost;
  y << YAML::Key << "iterations" << YAML::Value << fit.iterations;
  y << YAML::Key << "converged" << YAML::Value << fit.converged;
  y << YAML::Key << "fit_time_s" << YAML::Value << fit.fit_time_s;
  if (fit.bootstrap_replicas > 0) {
    y << YAML::Key << "bootstrap_replicas" << YAML::Value << fit.bootstrap_replicas;
    y << YAML::Key << "bootstrap_failed" << YAML::Value << fit.bootstrap_failed;
  }
  y << YAML::EndMap;
  y << YAML::Key << "logs" << YAML::Value << YAML::BeginSeq;
  for (const auto* set : {&train, &holdout}) {
    for (const WholeArmTrace& t : *set) {
      y << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << t.name << YAML::Key
        << "role" << YAML::Value << (set == &train ? "train" : "holdout") << YAML::Key << "mae_rad"
        << YAML::Value << YAML::Flow << t.mae_rad << YAML::Key << "rms_rad" << YAML::Value
        << YAML::Flow << t.rms_rad << YAML::EndMap;
    }
  }
  y << YAML::EndSeq;
  y << YAML::Key << "provenance" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "logs_hash" << YAML::Value << logs_hash;
  y << YAML::Key << "tool" << YAML::Value << tool;
  y << YAML::EndMap;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

std::string format_whole_arm_text(const WholeArmFit& fit, const std::vector<WholeArmTrace>& train,
                                  const std::vector<WholeArmTrace>& holdout,
                                  const plant::RobotDescription* robot) {
  std::string out = fmt::format(
      "identify --whole-arm: {} iterations, {:.1f} s, {}; residual RMS {:.2f} mrad; read delay "
      "{:.2f} ± {:.2f} ms\n",
      fit.iterations, fit.fit_time_s, fit.converged ? "converged" : "NOT converged",
      1e3 * fit.residual_rms_rad, 1e3 * fit.read_delay_s, 1e3 * fit.read_delay_stddev_s);
  out += fmt::format("  {:<12} {:>18} {:>18} {:>18} {:>16} {:>16} {:>18}\n", "joint", "k_t [N·m/A]",
                     "R [Ω]", "J_a [kg·m²]", "τ_c [N·m]", "τ_s [N·m]", "b [N·m·s/rad]");
  for (const WholeArmServo& s : fit.servos) {
    out += fmt::format(
        "  {:<12} {:>9.4f} ± {:<6.4f} {:>9.4f} ± {:<6.4f} {:>9.3e} ± {:<6.1e} {:>7.4f} ± "
        "{:<6.4f} {:>7.4f} ± {:<6.4f} {:>9.4f} ± {:<6.4f}\n",
        s.joint, s.torque_constant_nm_per_a(), s.torque_constant_stddev(), s.resistance_ohm(),
        s.resistance_stddev(), s.armature_kg_m2, s.stddev[2], s.coulomb_nm, s.stddev[3],
        s.coulomb_nm + s.static_excess_nm, s.static_stddev(), s.viscous_nm_s_per_rad, s.stddev[6]);
  }
  if (fit.payload_fitted) {
    out += fmt::format(
        "  payload: {:.4f} ± {:.4f} kg, centre of mass ({:.4f}, {:.4f}, {:.4f}) ± ({:.4f}, "
        "{:.4f}, {:.4f}) m\n",
        fit.payload_mass_kg, fit.payload_mass_stddev_kg, fit.payload_com_m[0], fit.payload_com_m[1],
        fit.payload_com_m[2], fit.payload_com_stddev_m[0], fit.payload_com_stddev_m[1],
        fit.payload_com_stddev_m[2]);
  }
  if (!fit.offset_hints.empty()) {
    std::string row;
    for (const WholeArmOffsetHint& h : fit.offset_hints) {
      row += fmt::format("{}{} {:+.2f} ± {:.2f} mrad", row.empty() ? "" : ", ",
                         fit.servos[static_cast<size_t>(h.joint)].joint, 1e3 * h.step_rad,
                         1e3 * h.step_stddev_rad);
    }
    out += "  note: these logs ask for encoder offsets (a score test at this fit: " + row +
           "); an arm whose encoders are off its kinematics biases every estimate above: refit "
           "with --fit-offsets (docs/identify.md, \"Calibration offsets\")\n";
  }
  if (fit.position_offsets_fitted) {
    std::string row;
    for (size_t j = 0; j < fit.servos.size(); ++j) {
      const WholeArmServo& s = fit.servos[j];
      row += j == 0 ? " " : ", ";
      if (!s.position_offset_fitted) {
        row += s.joint + " held (nothing in the dynamics depends on its angle)";
        continue;
      }
      row += fmt::format("{} {:+.2f} ± {:.2f} mrad", s.joint, 1e3 * s.position_offset_rad,
                         1e3 * s.position_offset_stddev_rad);
      if (robot != nullptr && j < robot->servos.size()) {
        const plant::JointServo& js = robot->servos[j];
        // A zero_ticks to set only for an offset three deviations from 0 (as the score test's
        // hints), with the deviation in ticks when it is more than half a tick.
        const double ticks = s.position_offset_stddev_rad / js.servo.rad_per_tick();
        const long z = corrected_zero_ticks(js, s);
        if (z == js.zero_ticks) {
          // nothing to set
        } else if (!offset_worth_setting(s)) {
          row += " (within three deviations of 0: zero_ticks as it is)";
        } else {
          row += fmt::format(" (zero_ticks {} → {}{})", js.zero_ticks, z,
                             ticks > 0.5 ? fmt::format(" ± {:.1f}", ticks) : std::string());
        }
      }
    }
    out += "  encoder offsets (reading − joint angle):" + row + "\n";
  }
  out += fmt::format(
      "  identifiability: information rank {} of {}, relative condition number {:.3g}; "
      "{}; ticks: {}; readings: {}\n",
      fit.information_rank, fit.information_columns, fit.relative_condition_number,
      fit.bootstrap_replicas > 0
          ? fmt::format("deviations from {} bootstrap replicas{} (the linearised ones below)",
                        fit.bootstrap_replicas,
                        fit.bootstrap_failed > 0
                            ? fmt::format(", {} more could not be fitted", fit.bootstrap_failed)
                            : std::string())
      : fit.simulated_deviation_replicas > 0
          ? fmt::format("deviations from {} simulated replicas (the noise in the firmware, "
                        "one Gauss-Newton step each, the readings' Jacobian continuous; their "
                        "residuals {:.3g} mrad RMS with an inflation of {:.3g}, the logs' {:.3g} "
                        "and {:.3g})",
                        fit.simulated_deviation_replicas, 1e3 * fit.simulated_residual_rms_rad,
                        fit.simulated_covariance_inflation, 1e3 * fit.residual_rms_rad,
                        fit.covariance_inflation)
      : fit.reading_noise_rad > 0.0
          ? fmt::format("deviations by a leverage-adjusted sandwich over {:.3g} s windows (the "
                        "covariance inflation, {:.2f}, not applied)",
                        fit.deviation_window_s, fit.covariance_inflation)
          : fmt::format("deviations include a covariance inflation of {:.2f} for correlated "
                        "residuals",
                        fit.covariance_inflation),
      // With whole-tick readings the staircase's encoder is the expected reading (the
      // rollout's ArmRolloutSetup::Encoder); the yaml's `ticks` keeps the bare name.
      fit.ticks == WholeArmOptions::TickModel::kStaircase && fit.reading_noise_rad > 0.0
          ? "staircase (the encoder as the expected reading)"
          : tick_model_name(fit.ticks),
      !(fit.reading_noise_rad > 0.0) ? std::string("continuous")
      : !fit.reading_noise_fitted
          ? fmt::format("whole ticks after {:.3g} mrad of noise", 1e3 * fit.reading_noise_rad)
      // On a bound the deviation is the unconstrained figure: not printed.
      : fit.reading_noise_at_bound == "lower"
          ? fmt::format("whole ticks after {:.3g} mrad of noise (fitted, at its lower bound, "
                        "0.05 tick)",
                        1e3 * fit.reading_noise_rad)
      : fit.reading_noise_at_bound == "upper"
          ? fmt::format("whole ticks after {:.3g} mrad of noise (fitted, at its upper bound, 1 "
                        "tick)",
                        1e3 * fit.reading_noise_rad)
          : fmt::format("whole ticks after {:.3g} ± {:.2g} mrad of noise (fitted)",
                        1e3 * fit.reading_noise_rad, 1e3 * fit.reading_noise_stddev_rad));
  if (fit.simulated_deviations_declined()) {
    const std::string kept = fit.deviation_window_s > 0.0
                                 ? "the residuals' sandwich's, which count part of it"
                                 : "the residuals' variance times (JᵀJ)⁻¹, scaled by the "
                                   "covariance inflation, which count part of it";
    const bool diverged = fit.simulated_residual_rms_rad == 0.0;  // no replica statistics
    out += fmt::format(
        "  note: the simulated replicas' deviations were declined: {}{}; {} {}. A model error "
        "biases the estimates, and neither deviation covers that bias (docs/identify.md, "
        "\"When the replicas are declined\")\n",
        fit.simulated_declined_because,
        diverged ? ""
                 : ", so the logs hold something the model misses (model error), which "
                   "replicas of the model do not contain",
        fit.bootstrap_replicas > 0 ? "the linearised deviations, which the bootstrap's replace,"
                                   : "the deviations",
        "are " + kept);
  } else if (fit.bootstrap_replicas == 0 && fit.deviation_window_s > 0.0) {
    // The sandwich's known limit (docs/identify.md, "Simulated deviations": on cool3 with
    // coasts, against 48 noise seeds, 4 of 19 within a factor 1.5 of the seeds' spread,
    // geometric mean 0.56; the simulated deviations 19 of 19, 1.02).
    out +=
        "  note: where the servos' firmware acts on the encoder's noise, as a real servo's does, "
        "these deviations can be about 1.8 times too small (most with joints coasting); the "
        "default, 64 simulated replicas (leave out --simulated-deviations 0), came within a "
        "factor 1.5 of the spread over noise seeds there (docs/identify.md, \"Which "
        "deviations by default\")\n";
  }
  if (const auto weak = weak_parameters(fit); !weak.empty()) {
    // The weakest few, one per line; whole-arm.yaml has them all.
    constexpr size_t kShown = 5;
    out += fmt::format(
        "  weakly determined (a deviation beyond {:.0f}% of the value, of the centre of mass's "
        "distance for its axes, a tick for an offset):\n",
        100.0 * kWeakRelativeDeviation);
    for (size_t i = 0; i < std::min(kShown, weak.size()); ++i) {
      const WholeArmWeakParameter& w = weak[i];
      out += fmt::format(
          "    {} {:.4g} ± {:.2g} ({:.1f} times that){}\n", w.name, w.value, w.stddev, w.relative,
          w.partner.empty()
              ? std::string()
              : fmt::format(": trades with {} (correlation {:+.3f})", w.partner, w.correlation));
    }
    if (weak.size() > kShown)
      out += fmt::format("    and {} more (whole-arm.yaml, identifiability.weakly_determined)\n",
                         weak.size() - kShown);
  }
  if (fit.linearised && fit.linearised->servos.size() == fit.servos.size()) {
    // The same columns, the linearised deviations (a sandwich's with whole-tick readings).
    out += "  linearised deviations, for comparison:\n";
    for (size_t j = 0; j < fit.servos.size(); ++j) {
      const WholeArmDeviations::Servo& d = fit.linearised->servos[j];
      WholeArmServo s = fit.servos[j];  // its values, the linearised deviations
      s.stddev = d.stddev;
      s.alpha_beta_covariance = d.alpha_beta_covariance;
      s.coulomb_static_excess_covariance = d.coulomb_static_excess_covariance;
      out += fmt::format(
          "  {:<12} {:>9} ± {:<6.4f} {:>9} ± {:<6.4f} {:>9} ± {:<6.1e} {:>7} ± {:<6.4f} {:>7} ± "
          "{:<6.4f} {:>9} ± {:<6.4f}\n",
          s.joint, "", s.torque_constant_stddev(), "", s.resistance_stddev(), "", s.stddev[2], "",
          s.stddev[3], "", s.static_stddev(), "", s.stddev[6]);
    }
    if (fit.payload_fitted) {
      out += fmt::format(
          "  payload: ± {:.4f} kg, centre of mass ± ({:.4f}, {:.4f}, {:.4f}) m\n",
          fit.linearised->payload_mass_stddev_kg, fit.linearised->payload_com_stddev_m[0],
          fit.linearised->payload_com_stddev_m[1], fit.linearised->payload_com_stddev_m[2]);
    }
  }
  if (fit.prior_relative_spread > 0.0) {
    out += fmt::format(
        "  priors: the robot file's values ± {:.3g}% (weighed against {:.2f} mrad of position "
        "noise)\n",
        100.0 * fit.prior_relative_spread, 1e3 * fit.prior_noise_rad);
  }
  out += fmt::format("  {:<40} {:>8}  MAE per joint [mrad]\n", "log", "role");
  for (const auto* set : {&train, &holdout}) {
    for (const WholeArmTrace& t : *set) {
      std::string row;
      for (double m : t.mae_rad) row += fmt::format(" {:6.2f}", 1e3 * m);
      out += fmt::format("  {:<40} {:>8} {}\n", std::filesystem::path(t.name).filename().string(),
                         set == &train ? "train" : "holdout", row);
    }
  }
  return out;
}

nlohmann::json whole_arm_json(const WholeArmFit& fit, const std::vector<WholeArmTrace>& train,
                              const std::vector<WholeArmTrace>& holdout,
                              const std::vector<std::string>& joint_files) {
  nlohmann::json j;
  j["schema"] = "smc-whole-arm/1";
  j["converged"] = fit.converged;
  j["iterations"] = fit.iterations;
  j["fit_time_s"] = fit.fit_time_s;
  j["read_delay_s"] = fit.read_delay_s;
  j["residual_rms_rad"] = fit.residual_rms_rad;
  j["covariance_inflation"] = fit.covariance_inflation;
  if (fit.deviation_window_s > 0.0) j["deviation_window_s"] = fit.deviation_window_s;
  if (fit.simulated_deviation_replicas > 0)
    j["simulated_deviation_replicas"] = fit.simulated_deviation_replicas;
  if (fit.simulated_residual_rms_rad > 0.0) {
    j["simulated_residual_rms_rad"] = fit.simulated_residual_rms_rad;
    j["simulated_covariance_inflation"] = fit.simulated_covariance_inflation;
  }
  if (fit.simulated_deviations_declined()) {
    j["simulated_deviations_declined"] = true;
    j["simulated_declined_because"] = fit.simulated_declined_because;
  }
  if (fit.bootstrap_replicas > 0) {
    j["bootstrap_replicas"] = fit.bootstrap_replicas;
    j["bootstrap_failed"] = fit.bootstrap_failed;
  }
  j["ticks"] = tick_model_name(fit.ticks);
  j["reading_noise_rad"] = fit.reading_noise_rad;
  if (fit.reading_noise_fitted) {
    j["reading_noise_fitted"] = true;
    j["reading_noise_stddev_rad"] = fit.reading_noise_stddev_rad;
    if (!fit.reading_noise_at_bound.empty())
      j["reading_noise_at_bound"] = fit.reading_noise_at_bound;
  }
  if (fit.prior_relative_spread > 0.0) {
    j["priors"] = {{"relative_spread", fit.prior_relative_spread},
                   {"noise_rad", fit.prior_noise_rad}};
  }
  j["relative_condition_number"] = fit.relative_condition_number;
  if (fit.payload_fitted) {
    j["payload"] = {{"mass_kg", fit.payload_mass_kg},
                    {"mass_stddev_kg", fit.payload_mass_stddev_kg},
                    {"com_m", fit.payload_com_m},
                    {"com_stddev_m", fit.payload_com_stddev_m}};
  }
  for (size_t i = 0; i < fit.servos.size(); ++i) {
    const WholeArmServo& s = fit.servos[i];
    j["joints"][s.joint] = {{"identification", joint_files[i]},
                            {"torque_constant_nm_per_a", s.torque_constant_nm_per_a()},
                            {"torque_constant_stddev_nm_per_a", s.torque_constant_stddev()},
                            {"resistance_ohm", s.resistance_ohm()},
                            {"resistance_stddev_ohm", s.resistance_stddev()},
                            {"armature_kg_m2", s.armature_kg_m2},
                            {"coulomb_nm", s.coulomb_nm},
                            {"static_nm", s.coulomb_nm + s.static_excess_nm},
                            {"viscous_nm_s_per_rad", s.viscous_nm_s_per_rad}};
    if (s.position_offset_fitted) {
      j["joints"][s.joint]["position_offset_rad"] = s.position_offset_rad;
      j["joints"][s.joint]["position_offset_stddev_rad"] = s.position_offset_stddev_rad;
    }
  }
  if (fit.position_offsets_fitted) j["position_offsets_fitted"] = true;
  for (const WholeArmWeakParameter& w : weak_parameters(fit)) {
    nlohmann::json e = {
        {"name", w.name}, {"value", w.value}, {"stddev", w.stddev}, {"over_bound", w.relative}};
    if (!w.partner.empty()) {
      e["trades_with"] = w.partner;
      e["correlation"] = w.correlation;
    }
    j["weakly_determined"].push_back(e);
  }
  for (const WholeArmOffsetHint& h : fit.offset_hints) {
    j["offsets_asked_for_rad"][fit.servos[static_cast<size_t>(h.joint)].joint] = {
        {"step", h.step_rad}, {"stddev", h.step_stddev_rad}};
  }
  for (const auto* set : {&train, &holdout}) {
    for (const WholeArmTrace& t : *set) {
      j["logs"].push_back({{"name", t.name},
                           {"role", set == &train ? "train" : "holdout"},
                           {"mae_rad", t.mae_rad},
                           {"rms_rad", t.rms_rad}});
    }
  }
  return j;
}

}  // namespace smc::identify
