#include "smc/identify/stiffness.h"

#include <algorithm>

#include "smc/plant/servo_model.h"

namespace smc::identify {

std::vector<StiffnessEntry> stiffness_table(const ServoFitResult& fit,
                                            const std::vector<FitLog>& logs,
                                            const ServoFitOptions& options) {
  plant::ServoModel servo;
  servo.ticks_per_turn = options.ticks_per_turn;
  const double ticks_per_rad = servo.ticks_per_rad();
  std::vector<StiffnessEntry> out;
  for (const FitLog& l : logs) {
    const bool seen =
        std::any_of(out.begin(), out.end(), [&](const StiffnessEntry& s) { return s.kp == l.kp; });
    if (seen) continue;
    const double vin = l.supply_v.empty() ? 0.0 : l.supply_v[0];
    const double factor =
        vin * l.kp * ticks_per_rad / (options.p_divisor * plant::kPwmFullScaleRaw);
    out.push_back(
        {l.kp, vin, fit.torque_per_volt_nm_per_v * factor, fit.torque_per_volt_stddev * factor});
  }
  return out;
}

}  // namespace smc::identify
