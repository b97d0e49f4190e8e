// Cross-validation on the training logs alone: the choices of an identification (model, loss,
// segment length) are made on out-of-fold scores, never on the held-out logs, which are scored
// once, after everything is chosen.
//
// Folds: leave-one-gain-out when the training logs span several firmware gains (kp) — each
// fold fits on the other gains and predicts the logs of one gain it has not seen, which is
// what a user asks of a model used at a new gain — else leave-one-log-out; no folds with a
// single training log.
#pragma once

#include <string>
#include <vector>

#include "smc/identify/servo_fit.h"

namespace smc::identify {

// How the training logs are split: "leave-one-gain-out", "leave-one-log-out" or "none".
struct CvPlan {
  std::string scheme = "none";
  std::vector<std::vector<size_t>> folds;  // per fold, the indices of the logs it leaves out
  std::vector<std::string> labels;         // per fold: "kp 100" or the log's name
};
CvPlan plan_cross_validation(const std::vector<FitLog>& train);

// One left-out log of a fold: its free-rollout score under the model fitted without it, and
// the out-of-fold residual (simulated − measured) per sample.
struct CvLogScore {
  LogScore score;
  std::vector<double> residual_rad;
};

struct CvFold {
  std::string label;                 // what it leaves out ("kp 100", or a log's name)
  std::vector<CvLogScore> left_out;  // the left-out logs, in training order
  double mae_rad = 0.0;              // mean MAE over its left-out logs [rad]
  double torque_on_mae_rad = 0.0;    // the same on torque-on samples only [rad]
  double train_mae_rad = 0.0;        // the fold's fit on its own training logs [rad]
  ServoFitResult fit;                // the fold's fit (without its left-out logs)
};

struct CvResult {
  std::string scheme = "none";
  std::vector<CvFold> folds;
  // Mean over every training log of its out-of-fold MAE (each log is left out exactly once);
  // 0 when scheme is "none".
  double mae_rad = 0.0;
  double torque_on_mae_rad = 0.0;
  bool available() const { return !folds.empty(); }
};

// Fits `options` (with `segment_s` as fit_servo_segmented) once per fold of `plan` and scores
// the left-out logs.
//
// The prediction band's model-error width from the folds: w_k = a (1 + c |goal_k − model_k|),
// a the 95% quantile of |r_k| / (1 + c |goal_k − model_k|) over the out-of-fold residuals
// (torque-on samples only for the transfer function), c [1/rad] the one of a small grid (0: a
// constant width) whose band is narrowest on average. Its check in CV: for each fold, the band
// of the fold's own fit widened by the width the other folds give (same c), and the share of
// the fold's left-out samples inside it (mean over folds).
struct BandCalibration {
  double model_error_rad = 0.0;             // from every fold [rad]
  double model_error_growth_per_rad = 0.0;  // ServoFitResult::model_error_growth_per_rad
  double cv_coverage = 0.0;  // share of out-of-fold samples inside (0 without 2 folds)
  double coverage_target = 0.95;
};
BandCalibration calibrate_band(const std::vector<FitLog>& train, const CvPlan& plan,
                               const CvResult& cv, const ServoFitOptions& options,
                               double coverage = 0.95);
// The share of `log`'s samples inside `band` (torque-on samples only for the transfer function).
double band_coverage(const PredictionBand& band, const FitLog& log, ServoModelKind kind);
// The `coverage` quantile of |r_k| / (1 + growth |goal_k − model_k|) over the samples of
// `residuals` (simulated − measured, per log, aligned with `logs`).
double residual_quantile(const std::vector<const std::vector<double>*>& residuals,
                         const std::vector<const FitLog*>& logs, ServoModelKind kind,
                         double coverage, double growth_per_rad = 0.0);
CvResult cross_validate(const std::vector<FitLog>& train, const CvPlan& plan,
                        const ServoFitOptions& options, double segment_s);

}  // namespace smc::identify
