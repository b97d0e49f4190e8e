// The fit trace of one log (OUT/<log>.fit.csv, read by `smc report`): per sample the goal, the
// measurement, the model's free rollout and its band (parameter uncertainty, widened by the
// cross-validated model error when there is one).
//
//   # <title>
//   # band: 95% of 40 rollouts with parameters drawn from the fit's covariance
//   t_s,goal_rad,measured_rad,model_rad,band_lower_rad,band_upper_rad,torque_on
#pragma once

#include <string>
#include <vector>

#include "smc/identify/servo_fit.h"

namespace smc::identify {

// CSV text of the trace; `model_rad` (simulate_fit) and `band` (prediction_band) per sample
// of `log`.
std::string format_fit_trace(const FitLog& log, const std::vector<double>& model_rad,
                             const PredictionBand& band, const std::string& title);

}  // namespace smc::identify
