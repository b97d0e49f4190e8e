// The JSON summary of `smc identify --json` (read by `smc report`): the chosen model's
// scores and parameters, every candidate model's, and the derived constants. Keys as in
// docs/identify.md; nlohmann's to_json / from_json.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "smc/identify/identification_file.h"

namespace smc::identify {

// One fitted model. JSON: cost, fit_time_s, holdout_mae_rad, iterations, model, parameters
// (an object keyed by name: {stddev, unit, value}), per_log, train_mae_rad.
struct ModelFitSummary {
  std::string model;                 // model_name()
  double train_mae_rad = 0.0;        // mean over the training logs [rad]
  double holdout_mae_rad = 0.0;      // mean over the held-out logs (0 without) [rad]
  double fit_time_s = 0.0;           // wall time of the fit [s]
  int iterations = 0;                // solver iterations
  double cost = 0.0;                 // final ½ Σ r² [rad²]
  std::vector<ScoredLog> per_log;    // training logs, then held out
  std::vector<Estimate> parameters;  // JSON keeps them sorted by name
};

// The summary. JSON: the chosen model's model, train_mae_rad, holdout_mae_rad, fit_time_s,
// per_log and parameters at the top level; logs_hash; models (every candidate, in fit
// order); out; and for a physical model stiffness_nm_per_rad ({kp, value, stddev}: no vin),
// back_emf_damping_nm_s_per_rad ({value, stddev}) and friction_bound ({v0_nm, v1_nm_per_rad,
// v2_nm_s2_per_rad2, coverage_achieved}).
struct IdentifySummary {
  ModelFitSummary chosen;  // the selected model (select_model); cost and iterations not in JSON
  std::vector<ModelFitSummary> models;               // every fitted candidate
  std::string logs_hash;                             // identification_logs_hash of the inputs
  std::string out;                                   // output directory
  std::vector<StiffnessEntry> stiffness_nm_per_rad;  // physical models; vin_v not in JSON
  std::optional<ValueWithStddev> back_emf_damping_nm_s_per_rad;  // physical models
  // Physical models; coverage_target and samples are not in the JSON.
  std::optional<FrictionBound> friction_bound;
};

// The summary of one fit result.
ModelFitSummary summarize_fit(const ServoFitResult& fit);

// The summary of a run: every candidate, the chosen one, what was derived from it.
IdentifySummary make_identify_summary(const std::vector<ServoFitResult>& candidates, size_t chosen,
                                      const IdentificationFile& file, const std::string& out_dir);

void to_json(nlohmann::json& j, const ModelFitSummary& s);
void from_json(const nlohmann::json& j, ModelFitSummary& s);
void to_json(nlohmann::json& j, const IdentifySummary& s);
// Accepts every summary `smc identify` writes; missing optional blocks stay empty. Throws
// nlohmann::json::exception on wrong types.
void from_json(const nlohmann::json& j, IdentifySummary& s);

}  // namespace smc::identify
