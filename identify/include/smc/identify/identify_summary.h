// The JSON summary of `smc identify --json` (read by `smc report`): the chosen model's
// scores and parameters, every candidate model's, and the derived constants. Keys as in
// docs/identify.md; nlohmann's to_json / from_json.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "smc/identify/identification_file.h"
#include "smc/identify/identify_run.h"

namespace smc::identify {

// One left-out fold of the cross-validation. JSON: label, mae_rad, torque_on_mae_rad,
// train_mae_rad, logs ({name, mae_rad, torque_on_mae_rad}).
struct CvFoldSummary {
  std::string label;                           // "kp 100", or the left-out log's name
  double mae_rad = 0.0;                        // mean out-of-fold MAE of its logs [rad]
  double torque_on_mae_rad = 0.0;              // the same on torque-on samples [rad]
  double train_mae_rad = 0.0;                  // the fold's own training MAE [rad]
  std::vector<ScoredLog> logs;                 // left-out logs (role "cv"; mae_rad; lag-1 unset)
  std::vector<double> logs_torque_on_mae_rad;  // per left-out log
  bool operator==(const CvFoldSummary&) const = default;
};

// One candidate (a model with its segment length and loss). JSON: model, label, segment_s,
// loss, cost, fit_time_s, iterations, parameters (an object keyed by name: {stddev, unit,
// value} or {at_bound, unit, value}), per_log, train_mae_rad, train_torque_on_mae_rad, and
// with cross-validation cv_scheme, cv_mae_rad, cv_torque_on_mae_rad, cv_folds; the chosen
// candidate also holdout_mae_rad and holdout_torque_on_mae_rad (the others never saw the
// held-out logs).
struct ModelFitSummary {
  std::string model;                       // model_name()
  std::string label;                       // IdentifyCandidate::label()
  double segment_s = 0.0;                  // [s], 0: whole logs
  std::string loss = "squares";            // "squares" or "huber"
  double train_mae_rad = 0.0;              // mean over the training logs [rad]
  double train_torque_on_mae_rad = 0.0;    // the same on torque-on samples [rad]
  bool scored_holdout = false;             // the chosen candidate, with held-out logs
  double holdout_mae_rad = 0.0;            // mean over the held-out logs [rad]
  double holdout_torque_on_mae_rad = 0.0;  // the same on torque-on samples [rad]
  std::string cv_scheme = "none";          // CvResult::scheme
  double cv_mae_rad = 0.0;                 // CvResult::mae_rad [rad]
  double cv_torque_on_mae_rad = 0.0;       // [rad]
  std::vector<CvFoldSummary> cv_folds;
  double fit_time_s = 0.0;           // wall time of the fit on every training log [s]
  int iterations = 0;                // solver iterations
  double cost = 0.0;                 // final ½ Σ r² [rad²]
  std::vector<ScoredLog> per_log;    // training logs, then held out
  std::vector<Estimate> parameters;  // JSON keeps them sorted by name
};

// The summary. JSON: the chosen candidate's model, label, train_mae_rad, holdout_mae_rad,
// cv_scheme, cv_mae_rad, cv_folds, fit_time_s, per_log and parameters at the top level;
// selected_by (IdentifyRunResult); logs_hash; models (every candidate, in the order tried);
// out; and for a physical model stiffness_nm_per_rad ({kp, value, stddev}: no vin),
// back_emf_damping_nm_s_per_rad ({value, stddev}) and friction_bound ({v0_nm, v1_nm_per_rad,
// v2_nm_s2_per_rad2, coverage_achieved}).
struct IdentifySummary {
  ModelFitSummary chosen;               // the selected candidate; cost and iterations not in JSON
  std::vector<ModelFitSummary> models;  // every candidate
  std::string selected_by;              // IdentifyRunResult::selected_by
  std::string logs_hash;                // identification_logs_hash of the inputs
  std::string out;                      // output directory
  std::vector<StiffnessEntry> stiffness_nm_per_rad;  // physical models; vin_v not in JSON
  std::optional<ValueWithStddev> back_emf_damping_nm_s_per_rad;  // physical models
  // Physical models; coverage_target and samples are not in the JSON.
  std::optional<FrictionBound> friction_bound;
  double covariance_inflation = 1.0;                     // of the chosen fit
  std::optional<PredictionBandSummary> prediction_band;  // of the chosen fit
};

// The summary of one candidate (`scored_holdout`: it is the chosen one and its held-out
// scores are reported).
ModelFitSummary summarize_candidate(const IdentifyCandidate& candidate, bool scored_holdout);

// The identification file of a run, what `smc identify` and smc.identify write: the chosen
// fit with its stiffness table and friction bound, the cross-validation it was chosen by and
// its prediction band (with folds), and the provenance.
IdentificationFile make_identification_file(const IdentifyRunResult& run, const std::string& joint,
                                            const std::string& logs_hash, const std::string& tool);

// The summary of a run: every candidate, the chosen one, what was derived from it.
IdentifySummary make_identify_summary(const IdentifyRunResult& run, const IdentificationFile& file,
                                      const std::string& out_dir);

void to_json(nlohmann::json& j, const ModelFitSummary& s);
void from_json(const nlohmann::json& j, ModelFitSummary& s);
void to_json(nlohmann::json& j, const IdentifySummary& s);
// Accepts every summary `smc identify` writes; missing optional blocks stay empty. Throws
// nlohmann::json::exception on wrong types.
void from_json(const nlohmann::json& j, IdentifySummary& s);

}  // namespace smc::identify
