#include "tde_common.h"

#include <fmt/format.h>

#include <algorithm>

#include "smc/control/converter.h"
#include "smc/plant/dynamics.h"

namespace smc::control {

TdeController::TdeController(JointVectord m_bar, double filter_hz, double delay_s, double period_s,
                             const plant::RobotDescription& robot)
    : m_bar_(std::move(m_bar)),
      alpha_(lowpass_alpha(filter_hz, period_s)),
      period_s_(period_s),
      delay_periods_(delay_s / period_s),
      prediction_(tde_prediction(robot, m_bar_)) {}

JointVectord tde_prediction(const plant::RobotDescription& robot, const JointVectord& m_bar) {
  const plant::ArmModel arm = robot.arm_with_payload();
  JointVectord home(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) home[i] = robot.home_rad[i];
  const plant::JointMatrixd m = plant::mass_matrix<double>(arm, home);
  JointVectord p(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) p[i] = std::clamp(1.0 - m_bar[i] / m(i, i), 0.0, 1.0);
  return p;
}

void TdeController::reset(const JointVectord&, const JointVectord& qd) {
  tde_.reset(qd);
}

JointVectord TdeController::estimate(const ControlInput& in, ControlOutput& out) noexcept {
  size_output(static_cast<int>(in.q.size()), out);
  JointVectord n_hat(in.q.size());
  tde_update<Eigen::Dynamic>(m_bar_, alpha_, period_s_, delay_periods_, prediction_, in.qd,
                             in.previous_torque_nm, tde_, n_hat);
  return n_hat;
}

// TDE alone needs M̄ < 2M; with the servo's position loop, the bus latency and the q̈ filter in
// the loop the usable range is much smaller (on cool3 the loop chatters from about 0.25 × M_ii,
// see docs/control.md), and 0.15 leaves margin for payload and posture changes.
std::vector<double> default_m_bar(const plant::RobotDescription& robot) {
  const plant::ArmModel arm = robot.arm_with_payload();
  JointVectord home(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) home[i] = robot.home_rad[i];
  const plant::JointMatrixd m = plant::mass_matrix<double>(arm, home);
  std::vector<double> out;
  for (int i = 0; i < arm.dof(); ++i) out.push_back(0.15 * m(i, i));
  return out;
}

GainSpec tde_delay_gain() {
  return {"tde_delay_s", "s",
          "loop delay the TDE pairs each q̈ with its torque over: reading age + the goal's "
          "wait for the firmware (one value)",
          GainConstraint::closed_interval(0.0, kMaxTdeDelayS, "tde_delay_s"), true};
}

double default_tde_delay_s(const plant::RobotDescription& robot) {
  return tde_delay_rule_s(robot, kAssumedBusLatencyS);
}

double tde_delay_periods(double delay_s, double period_s, const std::string& controller) {
  const double periods = delay_s / period_s;
  if (periods > kTdeHistory - 2) {
    throw GainError("tde_delay_s",
                    fmt::format("{}: tde_delay_s = {} s is {:.1f} control periods of {} s, "
                                "more than the {} the estimator keeps",
                                controller, delay_s, periods, period_s, kTdeHistory - 2));
  }
  return periods;
}

GainSpec accel_filter_gain() {
  return {"accel_filter_hz", "Hz", "q̈ low-pass cutoff, 0 = off (one value)",
          GainConstraint::non_negative(), true};
}

}  // namespace smc::control
