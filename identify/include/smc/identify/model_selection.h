// Which of several fitted models `smc identify --model all` keeps.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "smc/identify/servo_fit.h"

namespace smc::identify {

// The rule: the candidate with the lowest held-out free-rollout MAE (holdout_mae_rad) when
// held-out logs were scored (the candidate's `holdout` is not empty), else the lowest
// training MAE (train_mae_rad); on a tie the earlier candidate. Returns its index (0 if no
// score is below 1e300, e.g. all NaN). Throws std::invalid_argument on an empty list.
size_t select_model(const std::vector<ServoFitResult>& candidates);

// The candidates of `--model NAME`: "all" is every model (coulomb-viscous, stribeck,
// load-dependent, transfer-function, in that order), else the one named (parse_model; throws
// std::invalid_argument).
std::vector<ServoModelKind> candidate_models(const std::string& name);

}  // namespace smc::identify
