// Internal: what every fit's log needs, for one joint of a resampled log (fit_log.cpp).
#pragma once

#include <string>

#include "smc/identify/servo_fit.h"
#include "smc/plant/log.h"

namespace smc::identify::detail {

// Uniform samples, goals, positions, supply (column, or `default_vin` if > 0, or metadata
// vin_v), torque enable and the firmware gain of `joint`; the joint must move (> 0.01 rad) and
// its servo must be one the firmware model follows. InputError naming the source and field.
FitLog fit_log_common(const plant::ServoLog& log, const std::string& source,
                      const std::string& joint, double default_vin);

}  // namespace smc::identify::detail
