#include "smc/identify/fit_trace.h"

#include <fmt/format.h>

namespace smc::identify {

std::string format_fit_trace(const FitLog& log, const std::vector<double>& model_rad,
                             const PredictionBand& band, const std::string& title) {
  std::string csv = fmt::format(
      "# {}\n# band: {:.0f}% of {} rollouts with parameters drawn from the fit's covariance{}\n"
      "t_s,goal_rad,measured_rad,model_rad,band_lower_rad,band_upper_rad,torque_on\n",
      title, 100.0 * band.coverage, band.samples,
      band.model_error_rad > 0.0
          ? fmt::format(", widened by the model error {:.4g} rad x (1 + {:g}/rad |goal - model|)",
                        band.model_error_rad, band.model_error_growth_per_rad)
          : std::string());
  for (size_t k = 0; k < model_rad.size(); ++k) {
    csv += fmt::format("{:.4f},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{}\n",
                       static_cast<double>(k) * log.period_s, log.goal_rad[k], log.position_rad[k],
                       model_rad[k], band.lower_rad[k], band.upper_rad[k],
                       log.torque_on[k] > 0.5 ? 1 : 0);
  }
  return csv;
}

}  // namespace smc::identify
