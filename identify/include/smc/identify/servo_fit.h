// Identification of one servo on a known pendulum load (SPEC §5), by output error: simulate
// the servo firmware model of smc::plant on the recorded goals and fit the simulated position
// to the measured one, over several logs at once, with Ceres and automatic derivatives through
// the whole rollout.
//
// Models:
//   physical (SPEC eq. 3): J q̈ = τ_m − m g l sin(q − q_off) − τ_f(q̇),  J = m l² + I + J_a,
//     τ_m = (k_t/R)·duty·V_in − (k_t²/R)·q̇ while torque is on, 0 when off; duty from the
//     firmware P loop (whole ticks, PWM clamp). Friction variants: "coulomb-viscous"
//     (τ_s = τ_c), "stribeck" (τ_s ≥ τ_c, Stribeck velocity v_s) and "load-dependent"
//     (Stribeck plus μ|τ_m|: the gearbox's dry friction grows with the torque it transmits, as
//     the BAM project found for these servos). Dry friction is implicit (exact stiction), as in
//     the plant. The host reads positions one bus latency late: the fitted read delay δ.
//   transfer function (SPEC eq. 5): q = K ω_n² / (s² + 2ζω_n s + ω_n²) e^(−s T_d) q_cmd + c,
//     fitted on the torque-on samples.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "smc/identify/parameters.h"
#include "smc/plant/arm_model.h"
#include "smc/plant/log.h"
#include "smc/plant/robot_description.h"
#include "smc/plant/servo_model.h"

namespace smc::identify {

// The load of one arm joint: the arm's dynamics about that joint with the other joints where
// the log says they were (their motion's coupling torques are not modelled: record with the
// other joints holding or moving slowly).
struct ArmLoad {
  std::shared_ptr<const plant::ArmModel> arm;  // arm + payload, this joint's armature removed
  int joint = 0;                               // index of the identified joint
  std::vector<std::vector<double>> positions;  // measured position of every joint, per sample
};

// A log prepared for fitting: one joint, uniform period.
struct FitLog {
  std::string name;                                                 // file name
  double period_s = 0.005;                                          // sample period [s]
  std::vector<double> goal_rad, position_rad, supply_v, torque_on;  // per sample
  double velocity0_rad_s = 0.0;                                     // initial velocity
  double kp = 0.0;  // firmware Position P Gain of this log
  double load_mass_kg = 0.0, load_length_m = 0.0;
  double load_inertia_kg_m2 = 0.0;  // about the load's centre of mass (optional metadata)
  std::optional<ArmLoad> arm_load;  // set: an arm joint instead of the pendulum load
};

// Builds a FitLog for joint `joint` of `robot` (a robot description: URDF + servo map) from a
// resampled log that has every joint's position; the load is the arm (ArmLoad).
FitLog make_arm_fit_log(const plant::ServoLog& log, const std::string& source,
                        const std::string& joint, const plant::RobotDescription& robot);

// Builds a FitLog from a resampled ServoLog (metadata: kp.<joint>, load_mass_kg,
// load_length_m; vin from the vin column or metadata vin_v). Throws InputError naming the
// source and what is missing.
FitLog make_fit_log(const plant::ServoLog& log, const std::string& source,
                    const std::string& joint);

struct ServoFitOptions {
  ServoModelKind model = ServoModelKind::kLoadDependent;  // validates best on the shared logs
  double firmware_period_s = 0.001;                       // simulation step (the firmware tick)
  double p_divisor = 256.0;                               // D_kp of the servo (256 on the XL330)
  int ticks_per_turn = plant::kDefaultTicksPerTurn;       // encoder ticks per revolution
  double pwm_limit_raw = 885.0;                           // PWM Limit register (<= 885)
  bool robust_loss = false;          // Huber loss (scale huber_scale_rad) instead of squares
  double huber_scale_rad = 0.05;     // where the Huber loss turns linear [rad]
  bool quantize = true;              // the firmware compares whole ticks (as the servo does)
  int max_iterations = 100;          // Levenberg–Marquardt iterations at most
  double function_tolerance = 1e-8;  // stop when |Δcost|/cost falls below this
  int num_threads = 2;               // Ceres threads (results are deterministic for a fixed count)
  // Each log's initial position is fitted within ± this of its first sample [rad].
  double initial_position_bound_rad = 0.05;
  double gravity_m_s2 = 9.81;  // [m/s²]
  // Starting point of a physical fit (e.g. the datasheet values of a robot file); default:
  // values typical of an XL330.
  std::optional<plant::ServoModel> initial_servo;

  void validate() const;  // throws std::invalid_argument naming the field
};

// A fitted parameter with its standard deviation (from the Ceres covariance scaled by the
// residual variance; output-error residuals are correlated, see whiteness).
struct Estimate {
  std::string name;
  std::string unit;
  double value = 0.0;
  double stddev = 0.0;  // 0 when at_bound is set: a parameter on its bound has no deviation
  // "lower" or "upper": the fit stopped on that bound (the value is the bound, not an
  // estimate the data pins down); "held": not fitted, the starting value kept (the whole-arm
  // fit's Stribeck velocities); empty otherwise.
  std::string at_bound;
  // The delete-a-fold jackknife over the cross-validation folds (run_identification): how far
  // the value moves when one gain (or log) is left out, sqrt((G−1)/G Σ (θ_g − θ̄)²) over the G
  // fold fits; 0 without folds. Larger than `stddev` where the model errs differently at
  // different gains.
  double cv_stddev = 0.0;
  bool operator==(const Estimate&) const = default;
};

struct LogScore {
  std::string name;
  // Free-rollout mean absolute position error over every sample (the transfer function, which
  // models torque-on motion only: over its torque-on samples).
  double mae_rad = 0.0;
  double rms_rad = 0.0;
  double lag1_autocorrelation = 0.0;  // residual whiteness: 0 for white residuals
  // Over the torque-on samples only, for every model: what compares the transfer function
  // with the physical models like with like.
  double torque_on_mae_rad = 0.0;
};

// The score of a free rollout `simulated` (one position per sample of `log`).
LogScore score_rollout(const std::vector<double>& simulated, const FitLog& log,
                       ServoModelKind kind);

struct ServoFitResult {
  ServoModelKind model;
  std::vector<Estimate>
      parameters;  // the model's parameters (physical: k_t, R, J_a, friction, offset)
  // Row-major, parameters × parameters (fitted parametrisation): the Ceres covariance scaled
  // by the residual variance and by `covariance_inflation`.
  std::vector<double> covariance;
  // Output-error residuals are correlated over many samples (model error, not sensor noise):
  // the covariance of white residuals is scaled by Σ n / Σ (n / τ), τ the integrated
  // autocorrelation time of each log's residuals in samples (1 for white residuals).
  double covariance_inflation = 1.0;
  // The prediction band's model-error half-width at sample k: model_error_rad · (1 +
  // model_error_growth_per_rad · |goal_k − model_k|): the model errs most where the servo lags
  // its goal (stalls, saturation). run_identification calibrates both on the out-of-fold
  // residuals; 0: the band is the parameter uncertainty alone.
  double model_error_rad = 0.0;
  double model_error_growth_per_rad = 0.0;
  double cost = 0.0;  // final ½ Σ r²
  int iterations = 0;
  std::string termination;  // Ceres' message
  double fit_time_s = 0.0;
  std::vector<LogScore> train, holdout;
  double train_mae_rad = 0.0, holdout_mae_rad = 0.0;                      // mean over logs
  double train_torque_on_mae_rad = 0.0, holdout_torque_on_mae_rad = 0.0;  // torque-on samples
  // Derived for the converter (physical model), SPEC eq. (4), per kp of interest.
  double torque_per_volt_nm_per_v = 0.0, torque_per_volt_stddev = 0.0;        // k_t / R
  double back_emf_damping_nm_s_per_rad = 0.0, back_emf_damping_stddev = 0.0;  // B_e = k_t² / R
  // Correlation of k_t/R and k_t²/R in the fit (they are identified together: sample them
  // jointly, not as independent k_t and R).
  double torque_per_volt_back_emf_correlation = 0.0;

  std::string brief() const;  // one line for logs
  const Estimate& parameter(const std::string& name) const;
};

// SPEC eq. (2): |τ_f| ≤ v0 + v1 |q| + v2 q̇², the smallest such envelope (least mean bound over
// the samples) that covers `coverage` of the friction residuals.
struct FrictionBound {
  double v0_nm = 0.0;              // [N·m]
  double v1_nm_per_rad = 0.0;      // [N·m/rad]
  double v2_nm_s2_per_rad2 = 0.0;  // [N·m·s²/rad²]
  double coverage_target = 0.99;   // share of samples the bound is asked to cover
  double coverage_achieved = 0.0;  // share of samples under the bound
  size_t samples = 0;              // samples the bound was fitted on
  bool operator==(const FrictionBound&) const = default;
};

// The friction residual along the logs, τ_f = τ_m − J q̈ − m g l sin(q − q_off) with τ_m from
// the fitted motor model at the measured state and q̈, q̇ from central differences of the
// measured position (torque-off samples: τ_m = 0), and its envelope (2). Physical models only.
FrictionBound friction_bound(const ServoFitResult& fit, const std::vector<FitLog>& logs,
                             const ServoFitOptions& options, double coverage);

// Splits a log into consecutive segments of about `segment_s` (the last may be longer, up to
// 1.5×): each is fitted with its own initial position, so that a long log does not have to be
// followed in one free rollout from its first sample. Segments start from the measured
// velocity at their first sample.
std::vector<FitLog> split_log(const FitLog& log, double segment_s);

// Fits on `train`, scores the free rollout on `train` and `holdout`.
ServoFitResult fit_servo(const std::vector<FitLog>& train, const std::vector<FitLog>& holdout,
                         const ServoFitOptions& options);

// As fit_servo, but with `segment_s` > 0 each training log is fitted in segments of that
// length (split_log) and then scored whole (`train` holds the whole logs' free-rollout
// scores). `segment_s` = 0: fit_servo.
ServoFitResult fit_servo_segmented(const std::vector<FitLog>& train,
                                   const std::vector<FitLog>& holdout,
                                   const ServoFitOptions& options, double segment_s);

// Sets what the robot file knows about the servo of `joint`: its P divisor, PWM limit, and
// its model as the starting point of a physical fit. Throws smc::InputError for an unknown
// joint.
void use_robot_servo(const plant::RobotDescription& robot, const std::string& joint,
                     ServoFitOptions& options);

// The free-rollout scores of a fit on `logs`.
std::vector<LogScore> score_logs(const ServoFitResult& fit, const std::vector<FitLog>& logs,
                                 const ServoFitOptions& options);
// Recomputes the result's mean scores from its per-log train and holdout scores.
void update_means(ServoFitResult& fit);

// Free rollout of a fitted model on one log: the simulated position per sample.
std::vector<double> simulate_fit(const ServoFitResult& fit, const FitLog& log,
                                 const ServoFitOptions& options);

// The fitted-space parameter vector of a result: the parametrisation of `fit.covariance` (the
// rows of parameter_specs).
std::vector<double> fitted_parameters(const ServoFitResult& fit);

// What the parameter uncertainty means for the prediction: `samples` parameter vectors drawn
// from N(p̂, covariance) (clamped to the fit's bounds), each rolled out freely on the log;
// per sample, the central `coverage` interval of the simulated positions. For small
// uncertainties its half-width approaches z · sqrt(J Σ Jᵀ) (z = 1.96 at 95%).
struct PredictionBand {
  std::vector<double> lower_rad, upper_rad;  // per log sample
  int samples = 0;
  double coverage = 0.95;
  double model_error_rad = 0.0, model_error_growth_per_rad = 0.0;  // the fit's, if any
};
// With `fit.model_error_rad` > 0 each side is widened to sqrt(side² + w_k²), w_k the model
// error's half-width at that sample (ServoFitResult::model_error_rad): the model's own error,
// which the parameter uncertainty does not hold.
PredictionBand prediction_band(const ServoFitResult& fit, const FitLog& log,
                               const ServoFitOptions& options, int samples = 40,
                               double coverage = 0.95, std::uint64_t seed = 1);

// The integrated autocorrelation time of a residual series [samples]: 1 + 2 Σ ρ_k over the
// lags before the autocorrelation first drops to 0 or below (1 for white noise, up to n).
double integrated_autocorrelation_samples(const std::vector<double>& residuals);

}  // namespace smc::identify
