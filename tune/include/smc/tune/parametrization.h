// The search space of a controller's gains: a unit box [0, 1]^d mapped to gains, linearly or
// logarithmically within bounds, with SPEC §4's constraints built in (γ1 = γ2 + Δ, Δ > 0;
// K_max = K_min + span). The TDE inertia is tuned as a scale of its documented default.
#pragma once

#include <string>
#include <vector>

#include "smc/control/controller.h"
#include "smc/control/converter.h"
#include "smc/plant/robot_description.h"

namespace smc::tune {

struct TunedGain {
  std::string name;  // a gain of the controller, or a derived coordinate (see below)
  double lower, upper;
  bool log_scale;
};

class Parametrization {
 public:
  // The tunable gains of `controller` (kinematic has none: throws std::invalid_argument).
  // The untuned gains are the controller's defaults, with a TDE controller's tde_delay_s set
  // from `assumed_latency_s` (the latency plus one firmware tick, control's rule).
  Parametrization(const std::string& controller, const plant::RobotDescription& robot,
                  double assumed_latency_s = control::kAssumedBusLatencyS);

  int dimension() const { return static_cast<int>(coords_.size()); }
  // Gains for a point of the unit box (values are clamped into it).
  control::GainSet gains(const std::vector<double>& unit) const;
  // The unit-box point of the documented default gains (clamped into the bounds).
  std::vector<double> default_point() const;

 private:
  std::string controller_;
  control::GainSet defaults_;
  std::vector<TunedGain> coords_;
};

}  // namespace smc::tune
