// The control period's range, one rule for every reader of it (gain files, batches, the
// command line, the loop itself): from 0.1 ms (10 kHz, ten times the servos' firmware rate:
// faster is no control, only work) to 100 ms.
#pragma once

#include <fmt/format.h>

#include <string>

namespace smc::control {

inline constexpr double kMinControlPeriodS = 1e-4;
inline constexpr double kMaxControlPeriodS = 0.1;

// "" when `period_s` is in range, else "<period> s, expected 0.0001 <= period <= 0.1 s".
inline std::string control_period_problem(double period_s) {
  if (period_s >= kMinControlPeriodS && period_s <= kMaxControlPeriodS) return "";
  return fmt::format("{} s, expected {} <= period <= {} s", period_s, kMinControlPeriodS,
                     kMaxControlPeriodS);
}

}  // namespace smc::control
