#include "smc/control/converter.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace smc::control {

void ConverterParams::validate() const {
  if (joints.empty() || joints.size() > static_cast<size_t>(plant::kMaxJoints)) {
    throw std::invalid_argument("converter: needs 1..12 joints");
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    const ConverterJoint& j = joints[i];
    auto bad = [&](const char* field, double v, const char* expected) {
      throw std::invalid_argument(
          fmt::format("converter.joints[{}].{} = {}, expected {}", i, field, v, expected));
    };
    if (!(j.stiffness_nm_per_rad > 0.0 && std::isfinite(j.stiffness_nm_per_rad))) {
      bad("stiffness_nm_per_rad", j.stiffness_nm_per_rad, "> 0");
    }
    if (!(j.damping_nm_s_per_rad >= 0.0 && std::isfinite(j.damping_nm_s_per_rad))) {
      bad("damping_nm_s_per_rad", j.damping_nm_s_per_rad, ">= 0");
    }
    if (!(j.band_rad > 0.0 && std::isfinite(j.band_rad))) bad("band_rad", j.band_rad, "> 0");
    if (!(j.lower_rad < j.upper_rad)) bad("lower_rad", j.lower_rad, "< upper_rad");
    if (!(j.rad_per_tick >= 0.0 && std::isfinite(j.rad_per_tick))) {
      bad("rad_per_tick", j.rad_per_tick, ">= 0");
    }
    if (!(j.effort_limit_nm > 0.0)) bad("effort_limit_nm", j.effort_limit_nm, "> 0");
  }
  if (!(lookahead_s >= 0.0 && lookahead_s <= 0.1)) {
    throw std::invalid_argument(
        fmt::format("converter.lookahead_s = {}, expected 0..0.1 s", lookahead_s));
  }
}

double lookahead_rule_s(double bus_latency_s, double control_period_s) {
  return bus_latency_s + 0.5 * control_period_s;
}

double tde_delay_rule_s(const plant::RobotDescription& robot, double bus_latency_s) {
  double rate_hz = 0.0;
  for (const auto& s : robot.servos) rate_hz = std::max(rate_hz, s.servo.firmware.rate_hz);
  return bus_latency_s + (rate_hz > 0.0 ? 1.0 / rate_hz : 0.0);
}

ConverterParams make_converter(const plant::RobotDescription& robot, ConverterKind kind,
                               double lookahead_s) {
  ConverterParams p;
  p.kind = kind;
  p.lookahead_s = lookahead_s;
  for (int i = 0; i < robot.arm.dof(); ++i) {
    const plant::ServoModel& s = robot.servos[i].servo;
    ConverterJoint j;
    j.stiffness_nm_per_rad = plant::stiffness_nm_per_rad(s);
    j.damping_nm_s_per_rad = plant::back_emf_damping_nm_s_per_rad(s);
    j.band_rad = plant::unsaturated_band_rad(s);
    j.lower_rad = robot.arm.joints[i].lower_rad;
    j.upper_rad = robot.arm.joints[i].upper_rad;
    j.rad_per_tick = s.rad_per_tick();
    j.effort_limit_nm = std::min(1e9, robot.arm.joints[i].effort_limit_nm);
    p.joints.push_back(j);
  }
  p.validate();
  return p;
}

namespace {
// Round to the nearest whole number (ties to even) without a libm call: adding and removing
// 1.5·2^52 leaves the rounded value for |x| < 2^51 in IEEE double arithmetic.
inline double round_nearest(double x) {
  constexpr double kShift = 6755399441055744.0;
  volatile double shifted = x + kShift;  // volatile: keep the two roundings apart
  return shifted - kShift;
}
}  // namespace

void convert_torque(const ConverterParams& p, const JointVectord& torque_nm, const JointVectord& q,
                    const JointVectord& qd, const JointVectord& acceleration_rad_s2,
                    ConverterOutput& out) noexcept {
  const int n = static_cast<int>(p.joints.size());
  out.goal_rad.resize(n);
  out.achieved_torque_nm.resize(n);
  out.saturated.resize(n);
  out.at_limit.resize(n);
  const double h = p.kind == ConverterKind::kDynamic ? p.lookahead_s : 0.0;
  for (int i = 0; i < n; ++i) {
    const ConverterJoint& j = p.joints[i];
    if (!std::isfinite(torque_nm[i]) || !std::isfinite(q[i]) || !std::isfinite(qd[i])) {
      out.goal_rad[i] = std::isfinite(q[i]) ? q[i] : 0.5 * (j.lower_rad + j.upper_rad);
      out.achieved_torque_nm[i] = 0.0;
      out.saturated[i] = true;
      out.at_limit[i] = false;
      continue;
    }
    const double acc = std::isfinite(acceleration_rad_s2[i]) ? acceleration_rad_s2[i] : 0.0;
    // The state the servo will be in when the command acts (h = 0: the static converter).
    const double q_pred = q[i] + h * qd[i] + 0.5 * h * h * acc;
    const double qd_pred = qd[i] + h * acc;
    double torque = torque_nm[i];
    const bool over_effort = std::abs(torque) > j.effort_limit_nm;
    if (over_effort) torque = torque > 0.0 ? j.effort_limit_nm : -j.effort_limit_nm;
    double offset = (torque + j.damping_nm_s_per_rad * qd_pred) / j.stiffness_nm_per_rad;
    out.saturated[i] = over_effort || std::abs(offset) > j.band_rad;
    if (offset > j.band_rad) offset = j.band_rad;
    if (offset < -j.band_rad) offset = -j.band_rad;
    double goal = q_pred + offset;
    out.at_limit[i] = goal < j.lower_rad || goal > j.upper_rad;
    if (goal < j.lower_rad) goal = j.lower_rad;
    if (goal > j.upper_rad) goal = j.upper_rad;
    if (j.rad_per_tick > 0.0) {
      goal = round_nearest(goal / j.rad_per_tick) * j.rad_per_tick;
      // Rounding must not step outside the limits.
      if (goal < j.lower_rad) goal += j.rad_per_tick;
      if (goal > j.upper_rad) goal -= j.rad_per_tick;
    }
    out.goal_rad[i] = goal;
    out.achieved_torque_nm[i] =
        j.stiffness_nm_per_rad * (goal - q_pred) - j.damping_nm_s_per_rad * qd_pred;
  }
}

}  // namespace smc::control
