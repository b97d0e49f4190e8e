// Whole-arm identification (issue 16): every joint's servo and the arm's payload fitted at
// once to multi-joint logs, by an output-error fit of the whole arm's free rollout — each
// joint's firmware at the firmware rate on whole ticks, the rigid-body dynamics of the arm
// with the payload, the coupled dry friction, the read delay — to every joint's measured
// position (Ceres, automatic derivatives through the rollout).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smc/identify/identification_file.h"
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
  // The encoder's position offset [rad]: what the joint's reading is ahead of its angle in the
  // robot file's kinematics (a calibration error; the one-joint fit's position_offset_rad).
  // Fitted with WholeArmOptions::fit_position_offsets where the dynamics depend on the joint's
  // angle (position_offset_fitted); otherwise 0, held.
  double position_offset_rad = 0.0, position_offset_stddev_rad = 0.0;
  bool position_offset_fitted = false;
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
  // How the rollout takes the firmware's whole ticks (`--ticks`):
  //  - kStaircase (default): the goal registers in whole ticks, as the firmware takes them, and
  //    the encoder through a smooth staircase (ArmRolloutSetup::Encoder: the expected reading
  //    at the readings' noise when they are whole ticks, the default), so the firmware's dead
  //    band is there and the rollout still differentiable;
  //  - kGoals: goals in whole ticks, the encoder continuous;
  //  - kNone: goals as logged, the encoder continuous (the previous default).
  // docs/identify.md ("Whole arm") compares the three on known truth.
  enum class TickModel { kStaircase, kGoals, kNone };
  TickModel ticks = TickModel::kStaircase;
  bool fit_payload = true;  // the payload's mass and centre of mass (when the robot has one)
  // Each joint's encoder offset (`--fit-offsets`; WholeArmServo::position_offset_rad), within
  // ±0.2 rad, for the joints whose angle the arm's dynamics depend on (gravity, the inertia of
  // the links beyond): a first joint about a vertical axis is held at 0, nothing informs it.
  // An arm whose encoders are a degree off its kinematics biases everything else: on cool3's
  // validation logs with the shoulder 20 mrad and the elbow −14 mrad off, the payload came out
  // +51% and R −13% without it (docs/identify.md, "Calibration offsets").
  bool fit_position_offsets = false;
  // Without fit_position_offsets: a score test at the solution says whether the logs ask for
  // encoder offsets (WholeArmFit::offset_hints; one Jacobian more). The bootstrap's replicas
  // skip it.
  bool offset_score_test = true;
  int max_iterations = 60;  // Levenberg–Marquardt iterations at most
  // Levenberg–Marquardt stops when an iteration lowers the cost by less than this fraction.
  // 1e-6: on the slowest of the 12 validation seeds at 0.1 mrad (docs/identify.md, "Whole
  // arm") 25 iterations instead of 40 at 1e-9, 34 s instead of 61, every estimate within 0.015
  // of its deviation of the 1e-9 fit's (b by 0.01%).
  double function_tolerance = 1e-6;
  int num_threads = 2;                       // logs evaluated in parallel
  double initial_position_bound_rad = 0.05;  // each log's initial positions, ± the first sample
  double initial_read_delay_s = 0.002;       // starting point of the read delay [s]
  double max_read_delay_s = 0.02;            // its upper bound [s]
  // Priors (docs/identify.md, "Whole arm"): with prior_relative_spread > 0, a Gaussian prior
  // centred on the robot file's value with a standard deviation of that fraction of it on every
  // servo parameter the fit frees (α, β, J_a, τ_c, τ_s − τ_c, b) and on the payload's mass; on
  // each axis of the payload's centre of mass that fraction of its distance from the link's
  // origin. Each prior is one residual σ_n (p − p₀) / σ_p beside the logs' position residuals
  // [rad], σ_n = prior_noise_rad the position noise the logs are expected to carry, so that
  // where the logs say nothing the deviation reported is the prior's. 0: no priors.
  double prior_relative_spread = 0.0;
  double prior_noise_rad = 0.0005;
  // The readings (`--reading-noise`): the logged positions are whole ticks of the position plus
  // Gaussian noise, and the rollout's readings are their expected value (a smoothed staircase,
  // at least 0.05 tick of noise). fit_reading_noise (the default, `--reading-noise fit`): that
  // noise is a parameter of the fit, bounded to 0.05–1 tick of the coarsest joint's and started
  // at reading_noise_rad (a quarter tick when 0): least squares on the expected reading
  // estimates it consistently (the residual's mean square is the reading's variance plus the
  // expected readings' difference, least at the true noise). Otherwise reading_noise_rad is the
  // noise's standard deviation [rad] (`--reading-noise RAD`), 0 for readings compared as
  // continuous positions (`--reading-noise 0`, the default before). So a given noise, or none,
  // needs fit_reading_noise = false as well: with it true, reading_noise_rad is only the start.
  double reading_noise_rad = 0.0;
  bool fit_reading_noise = true;
  // The linearised deviations' sandwich (readings in whole ticks) takes the logs' score in
  // windows of this length [s] (`--deviation-window`), each window's adjusted for its leverage:
  // what is correlated within a window is kept, what is correlated across windows is not.
  // docs/identify.md ("Whole arm") measures 0.5 s against 1 and 2 s.
  double deviation_window_s = 0.5;
  // The linearised deviations from replicas instead of the residuals (`--simulated-deviations
  // N`, 64 by default; 0: the sandwich, or σ² H⁻¹ with continuous readings; deviation_window_s
  // still sets the sandwich kept where the replicas are declined and the offsets' score test): N
  // replicas of every training log made by the fit's own rollout at the solution with noise in its
  // firmware's encoder (the fitted reading noise, or the residuals' RMS with continuous readings;
  // in whole ticks, the firmware acting on it: detail::FirmwareNoise), and the deviations H⁻¹ C
  // H⁻¹, C the covariance over the replicas of the score Jᵀr they give at the solution (one
  // Gauss–Newton step each: no refit). Where the firmware acts on the noise, as a real servo's
  // does, the noise it feeds back moves the arm over many samples, which the residuals' windows do
  // not see (docs/identify.md, "Simulated deviations"). The reading noise's own deviation stays the
  // residuals' (continuous readings do not inform it; its correlations are then 0), and the
  // offsets' score test (offset_score_test) keeps the residuals' too. With a bootstrap
  // (bootstrap_whole_arm) these are the linearised deviations it keeps for comparison; its
  // replicas' fits skip them. The default: on the three validations whose firmware reads its noise,
  // as a real servo's does, they are within a factor 1.5 of the noise seeds' spread for 19 of 19,
  // 18 of 19 and 31 of 37 parameters where the sandwich is for 4, 17 and 29; on a plant whose
  // firmware reads a noise-free encoder they are about 1.5 times too large. Where the residuals
  // show model error, which the replicas do not contain, they are declined and the sandwich's kept
  // (WholeArmFit::simulated_deviations_declined; docs/identify.md, "Which deviations by
  // default").
  int simulated_deviation_replicas = 64;
  std::uint64_t simulated_deviation_seed = 1;
};

// "staircase", "goals", "none" (the names `--ticks` takes); parse_tick_model throws
// std::invalid_argument for any other name.
const char* tick_model_name(WholeArmOptions::TickModel t);
WholeArmOptions::TickModel parse_tick_model(const std::string& name);

// `--reading-noise`'s value into `o`: "fit" (fit_reading_noise) or a noise in 0..0.1 [rad],
// given (0: continuous readings). Throws std::invalid_argument ("'auto': expected a noise in
// 0..0.1 [rad] or 'fit'") for anything else; the command line and the Python binding share it.
void set_reading_noise(WholeArmOptions& o, const std::string& value);
void set_reading_noise(WholeArmOptions& o, double value_rad);

// A whole-arm fit's deviations (its WholeArmServo::stddev and covariances, the payload's, the
// read delay's and the noise's): what a bootstrap replaces, kept for comparison.
struct WholeArmDeviations {
  struct Servo {
    std::array<double, 7> stddev{};
    double alpha_beta_covariance = 0.0, coulomb_static_excess_covariance = 0.0;
    double position_offset_stddev_rad = 0.0;
  };
  std::vector<Servo> servos;
  double payload_mass_stddev_kg = 0.0;
  std::array<double, 3> payload_com_stddev_m{};
  double read_delay_stddev_s = 0.0, reading_noise_stddev_rad = 0.0;
};

// One bootstrap replica's fit (bootstrap_whole_arm): its estimates, as WholeArmFit's.
struct WholeArmReplicaEstimate {
  int replica = 0;  // 1..replicas
  int iterations = 0;
  double fit_time_s = 0.0;
  std::vector<WholeArmServo> servos;  // values only (no deviations)
  double payload_mass_kg = 0.0;
  std::array<double, 3> payload_com_m{};
  double read_delay_s = 0.0, reading_noise_rad = 0.0;
};

// A fit without encoder offsets (WholeArmOptions::fit_position_offsets false) whose logs ask
// for one: a score test at its solution (one Gauss–Newton step in the offsets of the joints
// whose angle the dynamics depend on, every other parameter re-optimised to first order) that
// lands beyond three of its deviations and at least a tick from 0. A hint to refit with
// --fit-offsets, not an estimate: the step is taken from a solution the offsets have biased.
struct WholeArmOffsetHint {
  int joint = 0;          // the arm's joint index
  double step_rad = 0.0;  // the step's offset [rad]
  double step_stddev_rad =
      0.0;  // its deviation, taken as the fit's are (the sandwich's with whole-tick readings)
};

// A parameter the logs leave weakly determined (weak_parameters): its reported deviation is
// beyond kWeakRelativeDeviation of its value (of the centre of mass's distance from its link's
// origin, for the payload's centre of mass), or an encoder offset's beyond one tick; with the
// parameter its linearised estimate is most correlated with, which is what it trades with.
struct WholeArmWeakParameter {
  std::string name;  // as in WholeArmFit::parameter_names
  double value = 0.0, stddev = 0.0;
  double relative = 0.0;  // the deviation over the bound it is judged by (> 1: weak)
  std::string partner;    // the most correlated other parameter; "" when none is |ρ| ≥ 0.5
  double correlation = 0.0;
};
inline constexpr double kWeakRelativeDeviation = 0.02;  // the 2% issue 16 asks of each estimate

struct WholeArmFit {
  std::vector<WholeArmServo> servos;             // one per arm joint, in the arm's order
  std::vector<WholeArmOffsetHint> offset_hints;  // WholeArmOffsetHint (empty: none)
  bool payload_fitted = false;
  bool position_offsets_fitted = false;  // any joint's encoder offset (WholeArmServo)
  double payload_mass_kg = 0.0, payload_mass_stddev_kg = 0.0;
  std::array<double, 3> payload_com_m{}, payload_com_stddev_m{};  // in the payload link's frame
  double read_delay_s = 0.0, read_delay_stddev_s = 0.0;
  // Identifiability (docs/identify.md, "Whole arm"): the rank of the Gauss–Newton information
  // JᵀJ over all `information_columns` free parameters (initial positions included;
  // eigenvalues above 1e-12 of the largest; with priors, of the precision that adds theirs),
  // and the condition number of the covariance of
  // the servo, payload and delay parameters relative to their values (initial positions
  // marginalised): √(largest / smallest relative variance along a principal direction).
  int information_rank = 0, information_columns = 0;
  double relative_condition_number = 0.0;
  // The parameters of interest by name, as the identification files name them, in one order:
  // per joint "<joint>.torque_constant_nm_per_a", ".resistance_ohm", ".armature_kg_m2",
  // ".coulomb_nm", ".static_nm", ".viscous_nm_s_per_rad"; then "payload.mass_kg",
  // "payload.com_x_m", "_y_m", "_z_m" (when fitted), "read_delay_s", "reading_noise_rad" (when
  // fitted), "<joint>.position_offset_rad" (the free offsets). Their correlation in the
  // linearised covariance (k_t, R and τ_s from α, β and τ_c, τ_s − τ_c by the delta method, the
  // initial positions marginalised; 0 where a parameter has no deviation); and the deviation
  // beyond which each is weakly determined (WholeArmWeakParameter; 0: not judged: the read
  // delay, the noise, and a parameter at 0, on its lower bound, or τ_s with no excess). A
  // bootstrap leaves the correlations as fitted.
  std::vector<std::string> parameter_names;
  Eigen::MatrixXd parameter_correlation;
  std::vector<double> weak_deviation_bound;
  double residual_rms_rad = 0.0;  // RMS of every training residual at the solution [rad]
  // The factor the white-residual covariance is scaled by for correlated residuals, Σ n / Σ (n /
  // τ) over every log's and joint's residual series, τ its integrated autocorrelation time in
  // samples (1: white residuals), as the one-joint fit's ServoFitResult::covariance_inflation.
  // Every deviation above includes it, but with reading_noise_rad > 0: the deviations are then
  // a sandwich's (H⁻¹ S H⁻¹, S the covariance of the score over windows of deviation_window_s,
  // each window's adjusted for its leverage), which needs none.
  double covariance_inflation = 1.0;
  double deviation_window_s = 0.0;  // the sandwich's window [s]; 0: no sandwich
  // WholeArmOptions::simulated_deviation_replicas: the replicas the linearised deviations
  // were taken from (0: none; the sandwich's window is then 0 too).
  int simulated_deviation_replicas = 0;
  // With simulated replicas asked for: their RMS difference from the readings the fit expects
  // [rad] and its covariance inflation (the replicas' mean), what residual_rms_rad and
  // covariance_inflation would be if the logs held the noise and nothing else. Where the
  // residuals are more than 1.5 times that RMS or their inflation more than 1.2 times that
  // inflation, the model misses something the replicas do not contain (model error, as on real
  // logs), and the replicas' deviations, which count the noise alone, are declined:
  // simulated_deviations_declined, simulated_deviation_replicas 0, the sandwich's deviations
  // kept (docs/identify.md, "When the replicas are declined").
  double simulated_residual_rms_rad = 0.0;
  double simulated_covariance_inflation = 0.0;
  std::string simulated_declined_because;  // which limit the residuals passed, or the replica
                                           // that diverged (then the replicas' statistics are 0)
  bool simulated_deviations_declined() const { return !simulated_declined_because.empty(); }
  double prior_relative_spread = 0.0, prior_noise_rad = 0.0;  // as WholeArmOptions (0: none)
  WholeArmOptions::TickModel ticks = WholeArmOptions::TickModel::kStaircase;  // as the options
  // The readings' noise [rad]: as the options, or as fitted (reading_noise_fitted, with its
  // deviation); 0: continuous readings.
  double reading_noise_rad = 0.0;
  bool reading_noise_fitted = false;
  double reading_noise_stddev_rad = 0.0;
  // A fitted noise that ended on a bound: "lower" (0.05 tick: the readings hold their tick as
  // if without noise), "upper" (1 tick); empty otherwise. Its deviation is then the
  // unconstrained figure.
  std::string reading_noise_at_bound;
  // Per training log, per joint: RMS of measured − rolled-out position [rad].
  std::vector<std::vector<double>> train_rms_rad;
  int iterations = 0;
  double final_cost = 0.0;  // ½ Σ r² over every training residual [rad²]
  double fit_time_s = 0.0;
  std::string ceres_report;  // Ceres' brief report
  bool converged = false;
  // After bootstrap_whole_arm: the replicas whose fits the deviations above are the spread of
  // (0: the deviations are the linearised ones, as fitted), the replicas that failed, and the
  // linearised deviations they replaced.
  int bootstrap_replicas = 0, bootstrap_failed = 0;
  std::optional<WholeArmDeviations> linearised;
  std::vector<WholeArmReplicaEstimate> bootstrap_estimates;  // the replicas fitted, in order
  WholeArmDeviations deviations() const;
};

// The parameters whose reported deviations (the bootstrap's after bootstrap_whole_arm) are
// beyond their bound (WholeArmFit::weak_deviation_bound), weakest first.
std::vector<WholeArmWeakParameter> weak_parameters(const WholeArmFit& fit);

// Fits `robot`'s servos (starting from the robot file's values) and payload to `logs`
// (resampled to a uniform period, every joint of the arm in each, named `sources` for
// messages). Throws InputError naming the log and field for a log that lacks a joint, its
// firmware gain or its excitation.
WholeArmFit fit_whole_arm(const plant::RobotDescription& robot,
                          const std::vector<plant::ServoLog>& logs,
                          const std::vector<std::string>& sources, const WholeArmOptions& options);

// The parametric bootstrap of a whole-arm fit (`smc identify --whole-arm --bootstrap N`,
// docs/identify.md "Whole arm"): the fitted arm is run again on each training log's goals and
// torque-off intervals (Bullet plant, the log's firmware gain and supply, the fitted read delay
// as its latency, the fitted reading noise in its servos' encoders, as a real servo's
// firmware reads the noisy position the host reads), `replicas` times with fresh noise; each
// replica is fitted as the logs were (same options, from the robot file's values); the
// spread of the replicas' estimates is the estimator's own under that noise. Unlike the
// linearised deviations it includes what the noise does through the firmware (a dither of
// the duty), which leaves no trace in the residuals.
struct WholeArmBootstrapOptions {
  int replicas = 0;                  // at least 2 (8 to 16 advised: a spread of 8 is ±25%)
  std::uint64_t seed = 1;            // replica r's log i has noise seed seed·1000003 + 1000 r + i
  int plant_substeps_per_tick = 10;  // the replicas' plant: physics steps per firmware tick
};

// `robot` with the fit's servo values (k_t, R, armature, friction) and payload.
plant::RobotDescription whole_arm_fitted_robot(const WholeArmFit& fit,
                                               const plant::RobotDescription& robot);

// One replica of training log `log` (resampled, as fitted): its goals (a natural cubic spline
// through them, so the goal written at each sample is the logged one) and its torque-off
// intervals, joint by joint, run on `fitted` (whole_arm_fitted_robot) with the log's firmware
// gain and first supply sample per joint, the fit's read delay and reading noise (the residual
// RMS when the readings were continuous), noise seed `seed`.
plant::ServoLog whole_arm_replica_log(const plant::RobotDescription& fitted, const WholeArmFit& fit,
                                      const plant::ServoLog& log, const std::string& source,
                                      std::uint64_t seed, int plant_substeps_per_tick);

// Replaces `fit`'s deviations by the standard deviations (and covariances) of
// `bootstrap.replicas` replicas' fits (`fit.linearised` keeps the ones it had). A replica whose
// fit fails (std::runtime_error) is counted in bootstrap_failed and skipped; std::runtime_error
// when fewer than 2 succeed. A log that cannot be replayed (whole_arm_replica_log) throws.
// `progress` (optional) is called after each replica: (done, total, that replica's fit time [s]).
void bootstrap_whole_arm(WholeArmFit& fit, const plant::RobotDescription& robot,
                         const std::vector<plant::ServoLog>& logs,
                         const std::vector<std::string>& sources, const WholeArmOptions& options,
                         const WholeArmBootstrapOptions& bootstrap,
                         const std::function<void(int, int, double)>& progress = {});

// The replicas' estimates of a bootstrapped fit as CSV (`smc identify --whole-arm --bootstrap
// N` writes OUT/bootstrap-replicas.csv): one row per replica fitted, the columns replica,
// iterations, fit_time_s, then per joint <joint>.torque_constant_nm_per_a, .resistance_ohm,
// .armature_kg_m2, .coulomb_nm, .static_nm, .viscous_nm_s_per_rad, then payload_mass_kg and
// payload_com_{x,y,z}_m (when fitted), read_delay_s, reading_noise_rad. Empty without replicas.
std::string format_bootstrap_replicas(const WholeArmFit& fit);

// How much `logs` inform the whole-arm fit's parameters at the robot file's values (the
// excitation design's criterion, `smc excite`): the Gauss–Newton information of the servo,
// payload and read-delay parameters with each log's initial positions marginalised, relative
// to the values (columns scaled by them, so the figure has no unit). The reading noise is not
// among them (options.fit_reading_noise is ignored: its reading_noise_rad is taken as given).
struct WholeArmInformation {
  int parameters = 0;
  int rank = 0;          // eigenvalues above 1e-12 of the largest
  double log_det = 0.0;  // ln det (D-optimality), eigenvalues floored at 1e-12 of the largest
  double condition_number = 0.0;  // √(largest / smallest eigenvalue)
  // What a fit to these logs would report, to first order: per parameter of interest, named
  // as WholeArmFit::parameter_names names them (per joint k_t, R, J_a, τ_c, τ_s and b, the
  // payload's mass and centre of mass when fitted, the read delay), its value here and its
  // linearised deviation per rad of reading noise, σ_i / σ from the pseudo-inverse of the
  // information (the initial positions marginalised; k_t, R and τ_s from α, β and τ_s − τ_c by
  // the delta method). Times the noise's deviation, it is the deviation a fit would report if
  // the readings were continuous with that noise: a lower bound for whole-tick readings.
  std::vector<std::string> names;
  std::vector<double> values, deviation_per_rad;
  // A parameter in a direction the logs do not inform at all (β and b with the torque on
  // throughout: k_t, R and b) has an infinite deviation. Over the servo parameters and the
  // payload's mass (the figures issue 16's 2% target is on): how many are so uninformed, and
  // of the others the largest deviation_per_rad / |value| and its parameter, the worst-informed.
  int uninformed_parameters = 0;
  double worst_relative_deviation_per_rad = 0.0;
  std::string worst_parameter;
  // JᵀJ over the fit's parameters (α, β, J_a, τ_c, τ_s − τ_c, b per joint, then as `names`
  // after the servos', before the delta method) with each log's initial positions
  // marginalised, in the parameters' own units. Each log's initial positions are its own, so
  // it adds over logs: `with` below.
  Eigen::MatrixXd marginal_information;
};
// `with`: the information of other logs at the same values and options (an earlier
// whole_arm_information's), added to these logs' as if they were given together, without
// their rollouts again (std::invalid_argument when its parameters differ, or with priors,
// which would count twice).
WholeArmInformation whole_arm_information(const plant::RobotDescription& robot,
                                          const std::vector<plant::ServoLog>& logs,
                                          const std::vector<std::string>& sources,
                                          const WholeArmOptions& options,
                                          const WholeArmInformation* with = nullptr);

// The fitted arm's free rollout on one log (its initial positions its first samples, as for a
// log not trained on), with what it is scored on.
struct WholeArmTrace {
  std::string name;
  double period_s = 0.0;
  std::vector<std::string> joints;
  // Per joint, per sample [rad].
  std::vector<std::vector<double>> goal_rad, measured_rad, model_rad;
  std::vector<double> kp;                    // per joint, the log's firmware Position P Gain
  std::vector<double> vin_v;                 // per joint, the first supply sample [V]
  std::vector<double> mae_rad, rms_rad;      // per joint, of measured − model
  std::vector<double> lag1_autocorrelation;  // per joint, of the residual
};
WholeArmTrace whole_arm_trace(const WholeArmFit& fit, const plant::RobotDescription& robot,
                              const plant::ServoLog& log, const std::string& source,
                              const WholeArmOptions& options);

// Every joint's RMS error [rad] of whole_arm_trace.
std::vector<double> whole_arm_rms_rad(const WholeArmFit& fit, const plant::RobotDescription& robot,
                                      const plant::ServoLog& log, const std::string& source,
                                      const WholeArmOptions& options);

// The fit's SPEC §7 fit trace: t, then per joint goal, measured and model [rad].
std::string format_whole_arm_trace(const WholeArmTrace& trace);

// One smc-identification/1 file per joint (model stribeck, the whole-arm fit's friction
// model; the Stribeck velocity `at_bound: held`), which a robot file's
// `joints.<j>.identification`, the tuner and the deployment read as they read a one-joint
// fit's: k_t, R, armature and friction with their deviations, the shared read delay, the
// derived α and B_e with their correlation, K_s per training gain, per-log scores.
std::vector<IdentificationFile> whole_arm_identification_files(
    const WholeArmFit& fit, const plant::RobotDescription& robot,
    const std::vector<WholeArmTrace>& train, const std::vector<WholeArmTrace>& holdout,
    const std::string& logs_hash, const std::string& tool);

// OUT/whole-arm.yaml (schema smc-whole-arm/1, docs/formats.md): the payload, the read delay,
// the identifiability figures, the solver's, every log's per-joint scores and the per-joint
// files' names.
std::string format_whole_arm_summary(const WholeArmFit& fit, const plant::RobotDescription& robot,
                                     const std::vector<WholeArmTrace>& train,
                                     const std::vector<WholeArmTrace>& holdout,
                                     const std::vector<std::string>& joint_files,
                                     const std::string& logs_hash, const std::string& tool);

// `smc identify --whole-arm --json`: schema smc-whole-arm/1, converged, iterations,
// fit_time_s, read_delay_s, residual_rms_rad, covariance_inflation, deviation_window_s (with
// the sandwich), simulated_deviation_replicas (with the simulated deviations),
// simulated_residual_rms_rad and simulated_covariance_inflation (whenever replicas were made),
// simulated_deviations_declined and simulated_declined_because (when declined), ticks, priors (when
// given), relative_condition_number, payload (when fitted), bootstrap_replicas and bootstrap_failed
// (after bootstrap_whole_arm), position_offsets_fitted, per joint its identification file and
// values (position_offset_rad and its stddev when fitted), per log its per-joint MAE and RMS.
nlohmann::json whole_arm_json(const WholeArmFit& fit, const std::vector<WholeArmTrace>& train,
                              const std::vector<WholeArmTrace>& holdout,
                              const std::vector<std::string>& joint_files);

// What `smc identify --whole-arm` prints: per joint the servo's values ± σ, the payload, the
// encoder offsets (when fitted: with `robot`, the zero_ticks each asks for), the
// identifiability and every log's per-joint MAE.
std::string format_whole_arm_text(const WholeArmFit& fit, const std::vector<WholeArmTrace>& train,
                                  const std::vector<WholeArmTrace>& holdout,
                                  const plant::RobotDescription* robot = nullptr);

}  // namespace smc::identify
