// One identification run, as `smc identify` does it: fit every candidate model on the
// training logs (in segments if asked), score them on the held-out logs, keep one
// (select_model) and derive its stiffness table and friction bound.
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "smc/identify/servo_fit.h"
#include "smc/identify/stiffness.h"

namespace smc::identify {

struct IdentifyRunOptions {
  std::vector<ServoModelKind> models = {ServoModelKind::kLoadDependent};  // candidates
  ServoFitOptions fit;     // for every candidate (its `model` is set per candidate)
  double segment_s = 0.0;  // > 0: fit the training logs in segments of this length [s]
  double coverage = 0.99;  // share of samples the friction bound (2) covers
};

struct IdentifyRunResult {
  std::vector<ServoFitResult> fits;       // per candidate, in order
  std::vector<ServoFitOptions> options;   // the options each candidate was fitted with
  size_t chosen = 0;                      // select_model(fits)
  std::vector<StiffnessEntry> stiffness;  // of the chosen model (physical models)
  std::optional<FrictionBound> bound;     // of the chosen model (physical models)

  const ServoFitResult& best() const { return fits[chosen]; }
  const ServoFitOptions& best_options() const { return options[chosen]; }
};

// Called before each candidate's fit (`fit` null) and after it (`fit` set).
using IdentifyProgress = std::function<void(ServoModelKind model, const ServoFitResult* fit)>;

IdentifyRunResult run_identification(const std::vector<FitLog>& train,
                                     const std::vector<FitLog>& holdout,
                                     const IdentifyRunOptions& options,
                                     const IdentifyProgress& progress = {});

}  // namespace smc::identify
