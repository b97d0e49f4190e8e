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
CvResult cross_validate(const std::vector<FitLog>& train, const CvPlan& plan,
                        const ServoFitOptions& options, double segment_s);

}  // namespace smc::identify
