// The stiffness of the servo's P loop per firmware gain (SPEC eq. 4), from a physical fit.
#pragma once

#include <vector>

#include "smc/identify/servo_fit.h"

namespace smc::identify {

// K_s at one firmware gain.
struct StiffnessEntry {
  double kp = 0.0;                 // firmware Position P Gain of the training logs
  double vin_v = 0.0;              // supply voltage: the first sample of the first such log [V]
  double value_nm_per_rad = 0.0;   // K_s [N·m/rad]
  double stddev_nm_per_rad = 0.0;  // its standard deviation [N·m/rad]
  bool operator==(const StiffnessEntry&) const = default;
};

// SPEC eq. (4) for every distinct kp of `logs` (in order of first appearance):
// K_s = α V_in kp (ticks/rad) / (D_kp 885), α = k_t/R the fit's torque per volt, D_kp =
// options.p_divisor, ticks/rad from options.ticks_per_turn; σ scales with α's σ.
std::vector<StiffnessEntry> stiffness_table(const ServoFitResult& fit,
                                            const std::vector<FitLog>& logs,
                                            const ServoFitOptions& options);

}  // namespace smc::identify
