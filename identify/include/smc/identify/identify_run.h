// One identification run, as `smc identify` does it: every candidate (model × segment length
// × loss) cross-validated on the training logs (cross_validation.h) and fitted on all of
// them; the one with the lowest cross-validated MAE kept (the training MAE when there is a
// single training log); only then the held-out logs scored, once, with the kept fit; its
// stiffness table and friction bound derived.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "smc/identify/cross_validation.h"
#include "smc/identify/servo_fit.h"
#include "smc/identify/stiffness.h"

namespace smc::identify {

struct IdentifyRunOptions {
  std::vector<ServoModelKind> models = {ServoModelKind::kLoadDependent};  // candidates
  ServoFitOptions fit;  // for every candidate (model and robust_loss are set per candidate)
  // Segment lengths to try [s] (0: whole logs; > 0: fit_servo_segmented).
  std::vector<double> segments_s = {0.0};
  std::vector<bool> robust_losses = {false};  // losses to try: false squares, true Huber
  double coverage = 0.99;                     // share of samples the friction bound (2) covers
};

// One candidate: its settings, its fit on every training log and its cross-validation.
struct IdentifyCandidate {
  ServoFitOptions options;
  double segment_s = 0.0;
  ServoFitResult fit;  // `holdout` is scored for the chosen candidate only
  CvResult cv;
  std::string label() const;  // "load-dependent", "load-dependent, 2 s segments, Huber"
};

struct IdentifyRunResult {
  std::vector<IdentifyCandidate> candidates;  // in the order tried
  size_t chosen = 0;
  // What the choice compared: "cv_mae_rad", "cv_torque_on_mae_rad" (when the transfer function
  // is a candidate: like with like), "train_mae_rad" or "train_torque_on_mae_rad" (no folds).
  std::string selected_by;
  // The chosen candidate's prediction band: model-error width from its folds, coverage in CV,
  // and (with held-out logs) the share of held-out samples inside its band (-1 without).
  BandCalibration band;
  double band_holdout_coverage = -1.0;
  std::vector<StiffnessEntry> stiffness;  // of the chosen model (physical models)
  std::optional<FrictionBound> bound;     // of the chosen model (physical models)

  const ServoFitResult& best() const { return candidates[chosen].fit; }
  const ServoFitOptions& best_options() const { return candidates[chosen].options; }
};

// Called before each candidate (`fit` null) and after it (`fit` set).
using IdentifyProgress =
    std::function<void(const IdentifyCandidate& candidate, const ServoFitResult* fit)>;

IdentifyRunResult run_identification(const std::vector<FitLog>& train,
                                     const std::vector<FitLog>& holdout,
                                     const IdentifyRunOptions& options,
                                     const IdentifyProgress& progress = {});

}  // namespace smc::identify
