#include "tde_common.h"

#include "smc/plant/dynamics.h"

namespace smc::control {

TdeController::TdeController(JointVectord m_bar, double filter_hz, double period_s)
    : m_bar_(std::move(m_bar)), alpha_(lowpass_alpha(filter_hz, period_s)), period_s_(period_s) {}

void TdeController::reset(const JointVectord&, const JointVectord& qd) {
  tde_.reset(qd);
}

JointVectord TdeController::estimate(const ControlInput& in, ControlOutput& out) noexcept {
  size_output(static_cast<int>(in.q.size()), out);
  JointVectord n_hat(in.q.size());
  tde_update<Eigen::Dynamic>(m_bar_, alpha_, period_s_, in.qd, in.previous_torque_nm, tde_, n_hat);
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

GainSpec accel_filter_gain() {
  return {"accel_filter_hz", "Hz", "q̈ low-pass cutoff, 0 = off (one value)",
          GainConstraint::non_negative(), true};
}

}  // namespace smc::control
