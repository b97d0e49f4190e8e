// Identification results (schema smc-identification/1, docs/formats.md): what `smc identify`
// writes to OUT/identification.yaml and what a tuning batch's `identification:` names.
//
//   schema: smc-identification/1
//   model: load-dependent
//   joint: pendulum
//   parameters:
//     torque_constant_nm_per_a: {value: 0.219, stddev: 0.0039, unit: N·m/A}
//     stribeck_velocity_rad_s: {value: 0.005, at_bound: lower, unit: rad/s}   # no stddev
//     ...
//   derived:                                  # physical models only (SPEC eq. 4)
//     back_emf_damping_nm_s_per_rad: {value: 0.0403, stddev: 0.00069}
//     torque_per_volt_nm_per_v: {value: 0.184, stddev: 0.0030}
//     torque_per_volt_back_emf_correlation: 0.93
//     stiffness_nm_per_rad:
//       - {kp: 100, vin_v: 7.3, value: 0.386, stddev: 0.0063}
//   friction_bound: {equation: ..., v0_nm: ..., v1_nm_per_rad: ..., v2_nm_s2_per_rad2: ...,
//                    coverage_target: 0.99, coverage_achieved: 0.990}   # physical models only
//   metrics: {train_mae_rad: ..., holdout_mae_rad: ..., cv_scheme: leave-one-gain-out,
//             cv_mae_rad: ..., cost: ..., iterations: ..., fit_time_s: ...,
//             covariance_inflation: ..., simulated_deviation_replicas: ...,
//             bootstrap_replicas: ...}   # the last two: whole arm, with
//                                        # --simulated-deviations, --bootstrap
//   prediction_band: {coverage_target: 0.95, model_error_rad: ..., cv_coverage: ...,
//                     holdout_coverage: ...}
//   logs:
//     - {name: ..., role: train, mae_rad: ..., rms_rad: ..., residual_lag1_autocorrelation: ...}
//   provenance: {logs_hash: fnv1a64:..., tool: smc identify 0.1.0}
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "smc/identify/servo_fit.h"
#include "smc/identify/stiffness.h"

namespace smc::identify {

inline constexpr const char* kIdentificationSchema = "smc-identification/1";

// A derived constant with its standard deviation (same unit as the value).
struct ValueWithStddev {
  double value = 0.0;
  double stddev = 0.0;
  bool operator==(const ValueWithStddev&) const = default;
};

// The converter constants of SPEC eq. (4) derived from a physical fit.
struct DerivedConstants {
  ValueWithStddev back_emf_damping_nm_s_per_rad;  // B_e = k_t²/R [N·m·s/rad]
  ValueWithStddev torque_per_volt_nm_per_v;       // α = k_t/R [N·m/V]
  // corr(α, B_e) of the fit, in [−1, 1]: draw α and B_e jointly (k_t = B_e/α, R = B_e/α²).
  double torque_per_volt_back_emf_correlation = 0.0;
  std::vector<StiffnessEntry> stiffness_nm_per_rad;  // K_s per training gain
  bool operator==(const DerivedConstants&) const = default;
};

// The score of one log under the chosen model.
struct ScoredLog {
  std::string name;                            // the log's path as given
  std::string role;                            // "train" or "holdout"
  double mae_rad = 0.0;                        // free-rollout mean absolute error [rad]
  double residual_lag1_autocorrelation = 0.0;  // whiteness: 0 for white residuals
  double rms_rad = 0.0;                        // residual RMS [rad] (SPEC §5)
  bool operator==(const ScoredLog&) const = default;
};

// The 95% prediction band of the chosen model (the plots' band): the parameter uncertainty
// widened by the model's own error, measured in cross-validation.
struct PredictionBandSummary {
  double coverage_target = 0.95;
  double model_error_rad = 0.0;             // half-width added for the model error [rad] ...
  double model_error_growth_per_rad = 0.0;  // ... times (1 + this · |goal − model|)
  double cv_coverage = 0.0;                 // share of out-of-fold samples inside (0: no folds)
  double holdout_coverage = -1.0;  // share of held-out samples inside (-1: no held-out logs)
  bool operator==(const PredictionBandSummary&) const = default;
};

struct IdentificationFile {
  ServoModelKind model = ServoModelKind::kLoadDependent;  // the chosen model
  std::string joint;                                      // the identified joint
  std::vector<Estimate> parameters;         // the model's parameters, in the fit's order
  std::optional<DerivedConstants> derived;  // physical models only
  // SPEC eq. (2) envelope (physical models only); `samples` is not stored (reads back as 0).
  std::optional<FrictionBound> friction_bound;
  double train_mae_rad = 0.0, holdout_mae_rad = 0.0;  // mean over logs [rad]
  double cost = 0.0;                                  // final ½ Σ r² [rad²]
  int iterations = 0;                                 // solver iterations
  double fit_time_s = 0.0;                            // wall time of the fit [s]
  double covariance_inflation = 1.0;                  // ServoFitResult::covariance_inflation
  int bootstrap_replicas = 0;  // the deviations' bootstrap replicas (whole arm; 0: linearised)
  // The replicas the linearised deviations were simulated from (whole arm,
  // `--simulated-deviations`; 0: from the residuals).
  int simulated_deviation_replicas = 0;
  std::string cv_scheme = "none";  // CvResult::scheme of the choice
  double cv_mae_rad = 0.0;         // its cross-validated MAE [rad]
  std::optional<PredictionBandSummary> prediction_band;
  std::vector<ScoredLog> logs;  // training logs, then held out
  std::string logs_hash;  // provenance: FNV-1a 64 over the input logs (identification_logs_hash)
  std::string tool;       // provenance: "smc identify <version>"

  // Set by the reader, not part of the content (ignored by ==).
  std::string source;                          // file name, for messages
  std::string content_hash;                    // FNV-1a 64 of the file's bytes ("fnv1a64:…")
  std::map<std::string, int> parameter_lines;  // line of each parameter's entry in the file
  std::map<std::string, int> field_lines;      // line of each top-level field

  // The parameter named `name`, or nullptr.
  const Estimate* find_parameter(const std::string& name) const;
  bool operator==(const IdentificationFile& other) const;  // content only
};

// The file of a fit: the result, the joint, the stiffness table and friction bound (physical
// models; empty / nullopt for the transfer function) and the provenance.
IdentificationFile make_identification_file(const ServoFitResult& fit, const std::string& joint,
                                            const std::vector<StiffnessEntry>& stiffness,
                                            const std::optional<FrictionBound>& bound,
                                            const std::string& logs_hash, const std::string& tool);

// The provenance hash of an identification: FNV-1a 64 over the bytes of every file in order
// ("fnv1a64:0123…"). Throws smc::InputError if a file cannot be read.
std::string identification_logs_hash(const std::vector<std::string>& paths);

// YAML text of the file (ends with a newline).
std::string format_identification_file(const IdentificationFile& file);
// Writes the file atomically (smc::write_file_atomic).
void write_identification_file(const std::string& path, const IdentificationFile& file);

// The file as text for a terminal: the model and its scores, the parameters ± σ, the per-log
// MAE, the stiffness table and the friction bound (what `smc identify` prints).
std::string format_identification_text(const IdentificationFile& file);

// Parses an identification file. Requires `schema: smc-identification/1` and a known `model`;
// every other block is optional, but what is there must have the right type. Throws
// smc::InputError naming file, line and field.
IdentificationFile read_identification_file(const std::string& path);
IdentificationFile parse_identification_file(const std::string& text, const std::string& source);

}  // namespace smc::identify
