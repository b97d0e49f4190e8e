// What the TDE-based controllers (tdc, ntsm-tde, abnftsmc) share: the time-delay estimate N̂ of
// SPEC §4 eq. (7) with its q̈ filter, the default-M̄ rule and the q̈-filter gain.
#pragma once

#include <vector>

#include "registry.h"
#include "smc/control/controller.h"
#include "smc/control/tde.h"

namespace smc::control {

// Base of TDC and NTSM-TDE: owns the estimator's state.
class TdeController : public Controller {
 public:
  // m_bar: M̄ [kg·m²] (n); filter_hz: q̈ low-pass cutoff [Hz], 0 = off; delay_s: the loop
  // delay the estimate pairs torques over (tde.h) [s]; period_s: L [s].
  TdeController(JointVectord m_bar, double filter_hz, double delay_s, double period_s,
                const plant::RobotDescription& robot);
  bool outputs_torque() const override { return true; }
  void reset(const JointVectord& q, const JointVectord& qd) override;

 protected:
  // Sizes the output and returns N̂ for this period [N·m] (n). Noexcept, allocation free.
  JointVectord estimate(const ControlInput& in, ControlOutput& out) noexcept;
  JointVectord m_bar_;  // M̄ [kg·m²] (n)

 private:
  double alpha_;             // low-pass smoothing factor, lowpass_alpha(filter_hz, period_s)
  double period_s_;          // L [s]
  double delay_periods_;     // the loop delay in control periods
  JointVectord prediction_;  // tde_prediction(robot, m_bar) (n)
  TdeState<Eigen::Dynamic> tde_;
};

// The default M̄ [kg·m²] (n): 0.15 × the diagonal of the nominal mass matrix at home
// (docs/control.md, "The M̄ rule").
std::vector<double> default_m_bar(const plant::RobotDescription& robot);

// The weight of the torque change over the loop delay in N̂ (tde.h), per joint: 1 − M̄/M_ii of
// the nominal model at home, clamped to [0, 1] (n).
JointVectord tde_prediction(const plant::RobotDescription& robot, const JointVectord& m_bar);

// The accel_filter_hz row of a TDE controller's gain table: one value, >= 0 (0 = off).
GainSpec accel_filter_gain();

// The tde_delay_s row: one value, 0..kMaxTdeDelayS — the delay from a torque's goal being sent
// to the velocity reading it shows in (the reading's age plus the goal's wait for the firmware
// tick), over which the estimate pairs each acceleration with its torque (tde.h).
inline constexpr double kMaxTdeDelayS = 0.05;
GainSpec tde_delay_gain();
// Its default [s]: the bus latency the loop assumes (converter.h kAssumedBusLatencyS) plus one
// firmware tick of the robot's servos (a goal waits up to a tick for the firmware, whose PWM
// then holds for a tick: docs/control.md, "TDE alignment").
double default_tde_delay_s(const plant::RobotDescription& robot);
// The delay in control periods, refused (GainError naming tde_delay_s) beyond what the
// estimator's history holds at `period_s`.
double tde_delay_periods(double delay_s, double period_s, const std::string& controller);

}  // namespace smc::control
