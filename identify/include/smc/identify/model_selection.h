// Which of several fitted models `smc identify --model all` keeps.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "smc/identify/servo_fit.h"

namespace smc::identify {

// The index of the lowest score (the earlier one on a tie; 0 if none is below 1e300, e.g. all
// NaN). Which score: see run_identification (the cross-validated MAE, never the held-out
// logs'). Throws std::invalid_argument on an empty list.
size_t select_model(const std::vector<double>& scores);

// The candidates of `--model NAME`: "all" is every model (coulomb-viscous, stribeck,
// load-dependent, load-stiction, load-asymmetric, transfer-function, in that order), else the
// comma-separated ones named (parse_model; throws std::invalid_argument).
std::vector<ServoModelKind> candidate_models(const std::string& name);

}  // namespace smc::identify
