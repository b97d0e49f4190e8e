#include "smc/control/control_loop.h"
#include "smc/control/control_period.h"

#include <fmt/format.h>

#include <stdexcept>

namespace smc::control {

namespace {
std::vector<std::string> joint_names(const plant::ArmModel& arm) {
  std::vector<std::string> names;
  for (const auto& j : arm.joints) names.push_back(j.name);
  return names;
}
}  // namespace

ControlLoop::ControlLoop(const plant::ArmModel& arm, Controller& controller,
                         ConverterParams converter, double control_period_s,
                         const GuardOptions& guard)
    : n_(arm.dof()),
      controller_(controller),
      converter_(std::move(converter)),
      guard_(joint_names(arm), control_period_s, guard) {
  if (n_ < 1 || n_ > plant::kMaxJoints) {
    throw std::invalid_argument(
        fmt::format("control loop: {} joints, expected 1..{}", n_, plant::kMaxJoints));
  }
  if (const std::string p = control_period_problem(control_period_s); !p.empty()) {
    throw std::invalid_argument("control_period_s = " + p);
  }
  if (controller_.outputs_torque()) {
    converter_.validate();
    if (static_cast<int>(converter_.joints.size()) != n_) {
      throw std::invalid_argument(
          fmt::format("the converter has {} joints, the arm {}", converter_.joints.size(), n_));
    }
  }
  lower_rad_.resize(n_);
  upper_rad_.resize(n_);
  for (int j = 0; j < n_; ++j) {
    lower_rad_[j] = arm.joints[static_cast<size_t>(j)].lower_rad;
    upper_rad_[j] = arm.joints[static_cast<size_t>(j)].upper_rad;
  }
  reset(JointVectord::Zero(n_), JointVectord::Zero(n_));
}

void ControlLoop::reset(const JointVectord& q, const JointVectord& qd) {
  controller_.reset(q, qd);
  guard_.reset(q, qd);
  in_.previous_torque_nm = JointVectord::Zero(n_);
  in_.previous_saturated = JointVectord::Zero(n_);
}

LoopStatus ControlLoop::step(const plant::TrajectorySample& reference, LoopMeasurement& m,
                             LoopCommand& command) noexcept {
  command.torque_desired_nm.setZero(n_);
  command.torque_achieved_nm.setZero(n_);
  command.sliding_rad.setZero(n_);
  command.switching_gain_rad_s2.setZero(n_);
  command.converter_saturated.setConstant(n_, false);
  command.at_limit.setConstant(n_, false);

  const MeasurementGuard::Verdict verdict =
      guard_.check(m.position_rad, m.velocity_rad_s, reference.position_rad);
  if (verdict == MeasurementGuard::Verdict::kFault) {
    command.goal_rad = m.position_rad;  // hold where the arm was last seen (the prediction)
    return LoopStatus::kFault;
  }
  in_.time_s = m.time_s;
  in_.q_d = reference.position_rad;
  in_.qd_d = reference.velocity_rad_s;
  in_.qdd_d = reference.acceleration_rad_s2;
  in_.q = m.position_rad;
  in_.qd = m.velocity_rad_s;
  controller_.step(in_, out_);
  if (controller_.outputs_torque()) {
    convert_torque(converter_, out_.torque_nm, in_.q, in_.qd, out_.expected_acceleration_rad_s2,
                   conv_);
    in_.previous_torque_nm = conv_.achieved_torque_nm;  // the TDE's τ(t − L) next period
    command.goal_rad = conv_.goal_rad;
    command.torque_desired_nm = out_.torque_nm;
    command.torque_achieved_nm = conv_.achieved_torque_nm;
    command.converter_saturated = conv_.saturated;
    command.at_limit = conv_.at_limit;
  } else {
    command.goal_rad = out_.goal_rad;
  }
  command.sliding_rad = out_.sliding;
  command.switching_gain_rad_s2 = out_.switching_gain;
  if (!command.goal_rad.allFinite()) {
    command.goal_rad = m.position_rad;
    return LoopStatus::kNonFiniteGoal;
  }
  for (int j = 0; j < n_; ++j) {
    double& g = command.goal_rad[j];
    if (g < lower_rad_[j] || g > upper_rad_[j]) {
      command.at_limit[j] = true;
      g = g < lower_rad_[j] ? lower_rad_[j] : upper_rad_[j];
    }
    in_.previous_saturated[j] = (command.converter_saturated[j] || command.at_limit[j]) ? 1.0 : 0.0;
  }
  return verdict == MeasurementGuard::Verdict::kRepaired ? LoopStatus::kRepaired : LoopStatus::kOk;
}

}  // namespace smc::control
