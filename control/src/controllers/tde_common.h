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
  // m_bar: M̄ [kg·m²] (n); filter_hz: q̈ low-pass cutoff [Hz], 0 = off; period_s: L [s].
  TdeController(JointVectord m_bar, double filter_hz, double period_s);
  bool outputs_torque() const override { return true; }
  void reset(const JointVectord& q, const JointVectord& qd) override;

 protected:
  // Sizes the output and returns N̂ for this period [N·m] (n). Noexcept, allocation free.
  JointVectord estimate(const ControlInput& in, ControlOutput& out) noexcept;
  JointVectord m_bar_;  // M̄ [kg·m²] (n)

 private:
  double alpha_;     // low-pass smoothing factor, lowpass_alpha(filter_hz, period_s)
  double period_s_;  // L [s]
  TdeState<Eigen::Dynamic> tde_;
};

// The default M̄ [kg·m²] (n): 0.15 × the diagonal of the nominal mass matrix at home
// (docs/control.md, "The M̄ rule").
std::vector<double> default_m_bar(const plant::RobotDescription& robot);

// The accel_filter_hz row of a TDE controller's gain table: one value, >= 0 (0 = off).
GainSpec accel_filter_gain();

}  // namespace smc::control
