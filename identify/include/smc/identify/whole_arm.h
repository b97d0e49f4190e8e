// Whole-arm identification (issue 16): every joint's servo and the arm's payload fitted at
// once to multi-joint logs, by an output-error fit of the whole arm's free rollout — each
// joint's firmware at the firmware rate on whole ticks, the rigid-body dynamics of the arm
// with the payload, the coupled dry friction, the read delay — to every joint's measured
// position (Ceres, automatic derivatives through the rollout).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "smc/plant/log.h"
#include "smc/plant/robot_description.h"

namespace smc::identify {

// One joint's servo as the whole-arm fit finds it. α = k_t/R and β = k_t²/R are what the
// rollout is sensitive to; k_t = β/α and R = β/α² follow.
struct WholeArmServo {
  std::string joint;
  double alpha_nm_per_v = 0.0;           // k_t/R [N·m/V]
  double beta_nm_s_per_rad = 0.0;        // k_t²/R, back-EMF damping [N·m·s/rad]
  double armature_kg_m2 = 0.0;           // J_a
  double coulomb_nm = 0.0;               // τ_c
  double static_excess_nm = 0.0;         // τ_s − τ_c
  double stribeck_velocity_rad_s = 0.1;  // v_s
  double viscous_nm_s_per_rad = 0.0;     // b
  // Of the seven above, in their order, from the Gauss–Newton covariance (NaN: the held
  // Stribeck velocity, or a covariance that could not be computed). A parameter on its bound
  // gets the unconstrained figure: not yet reported apart, as the one-joint fit does.
  std::array<double, 7> stddev{};
  double alpha_beta_covariance = 0.0;             // cov(α, β)
  double coulomb_static_excess_covariance = 0.0;  // cov(τ_c, τ_s − τ_c)
  double torque_constant_nm_per_a() const { return beta_nm_s_per_rad / alpha_nm_per_v; }
  double resistance_ohm() const { return beta_nm_s_per_rad / (alpha_nm_per_v * alpha_nm_per_v); }
  // Their deviations by the delta method from α, β and cov(α, β); τ_s's from τ_c and the excess.
  double torque_constant_stddev() const;
  double resistance_stddev() const;
  double static_stddev() const;
  double alpha_beta_correlation() const;
};

struct WholeArmOptions {
  double firmware_period_s = 0.001;  // the rollout's step (the firmware tick) [s]
  bool quantize = true;              // goal registers and encoders in whole ticks
  bool fit_payload = true;  // the payload's mass and centre of mass (when the robot has one)
  int max_iterations = 60;  // Levenberg–Marquardt iterations at most
  double function_tolerance = 1e-9;
  int num_threads = 2;                       // logs evaluated in parallel
  double initial_position_bound_rad = 0.05;  // each log's initial positions, ± the first sample
  double initial_read_delay_s = 0.002;       // starting point of the read delay [s]
  double max_read_delay_s = 0.02;            // its upper bound [s]
};

struct WholeArmFit {
  std::vector<WholeArmServo> servos;  // one per arm joint, in the arm's order
  bool payload_fitted = false;
  double payload_mass_kg = 0.0, payload_mass_stddev_kg = 0.0;
  std::array<double, 3> payload_com_m{}, payload_com_stddev_m{};  // in the payload link's frame
  double read_delay_s = 0.0, read_delay_stddev_s = 0.0;
  // Identifiability (docs/identify.md, "Whole arm"): the rank of the Gauss–Newton information
  // JᵀJ over all `information_columns` free parameters (initial positions included;
  // eigenvalues above 1e-12 of the largest), and the condition number of the covariance of
  // the servo, payload and delay parameters relative to their values (initial positions
  // marginalised): √(largest / smallest relative variance along a principal direction).
  int information_rank = 0, information_columns = 0;
  double relative_condition_number = 0.0;
  double residual_rms_rad = 0.0;  // RMS of every training residual at the solution [rad]
  // Per training log, per joint: RMS of measured − rolled-out position [rad].
  std::vector<std::vector<double>> train_rms_rad;
  int iterations = 0;
  double fit_time_s = 0.0;
  std::string ceres_report;  // Ceres' brief report
  bool converged = false;
};

// Fits `robot`'s servos (starting from the robot file's values) and payload to `logs`
// (resampled to a uniform period, every joint of the arm in each, named `sources` for
// messages). Throws InputError naming the log and field for a log that lacks a joint, its
// firmware gain or its excitation.
WholeArmFit fit_whole_arm(const plant::RobotDescription& robot,
                          const std::vector<plant::ServoLog>& logs,
                          const std::vector<std::string>& sources, const WholeArmOptions& options);

// Every joint's RMS error [rad] of the fitted arm's free rollout on `log` (one not trained on:
// its initial positions are its first samples).
std::vector<double> whole_arm_rms_rad(const WholeArmFit& fit, const plant::RobotDescription& robot,
                                      const plant::ServoLog& log, const std::string& source,
                                      const WholeArmOptions& options);

}  // namespace smc::identify
