// Torque-to-position converters, SPEC §3: turn the torque τ_d a controller wants at each joint
// into the goal position that makes the position-mode servo produce it.
//
// In its unsaturated band the servo is the spring-damper of SPEC eq. (4),
//   τ_m = K_s (q_cmd − q) − B_e q̇,
// so the static converter inverts it at the measured state:
//   q_cmd = q + (τ_d + B_e q̇) / K_s.
// The dynamic converter (a torque-position transformer after Khatib et al. 2008) inverts it at
// the state the servo will be in when the command acts: the measurement is one bus latency
// old and the goal is held for a control period, so q and q̇ are predicted `lookahead_s`
// ahead with the acceleration the controller asked for. Both then clamp |q_cmd − q| to the
// unsaturated band, clamp to the joint limits, round to whole ticks, and flag each clamp.
// A desired torque beyond the joint's effort limit (URDF `<limit effort>`) is clamped to it
// first and flagged as saturated.
#pragma once

#include <string>
#include <vector>

#include "smc/plant/robot_description.h"
#include "smc/plant/types.h"

namespace smc::control {

using plant::JointVectord;

// Per-joint constants of the converter (derived from a servo model or an identification).
struct ConverterJoint {
  double stiffness_nm_per_rad = 1.0;         // K_s of eq. (4)
  double damping_nm_s_per_rad = 0.0;         // B_e of eq. (4)
  double band_rad = 1.0;                     // unsaturated half-width of |q_cmd − q|
  double lower_rad = -1e9, upper_rad = 1e9;  // joint limits for the goal
  double rad_per_tick = 0.0;                 // goal resolution; 0 = no rounding
  double effort_limit_nm = 1e9;              // |τ_d| is clamped to this first (URDF effort)
};

enum class ConverterKind { kStatic, kDynamic };

struct ConverterParams {
  ConverterKind kind = ConverterKind::kDynamic;
  std::vector<ConverterJoint> joints;  // (n)
  double lookahead_s = 0.003;          // dynamic: prediction horizon (bus latency + half a period)

  // Throws std::invalid_argument naming the field and joint.
  void validate() const;
};

// The bus latency the lookahead rule assumes when nothing better is known [s].
inline constexpr double kAssumedBusLatencyS = 0.002;

// The dynamic converter's lookahead rule: the reading is one bus latency old and the goal is
// held for one control period, so the state is predicted latency + period / 2 ahead [s].
// Every caller (tuner, simulation, deployment) uses this rule.
double lookahead_rule_s(double bus_latency_s, double control_period_s);

// The TDE's loop delay (the tde_delay_s gain of tdc, ntsm-tde, abnftsmc) for a stated bus
// latency: the latency plus one firmware tick of the robot's servos (a goal waits up to a tick
// for the firmware, whose PWM then holds a tick) [s]. The gains' default uses
// kAssumedBusLatencyS; the tuner its batch's assumed_latency_s (docs/control.md).
double tde_delay_rule_s(const plant::RobotDescription& robot, double bus_latency_s);

// K_s, B_e, band and limits from the robot's servo models (SPEC eq. 4 and §3).
ConverterParams make_converter(const plant::RobotDescription& robot, ConverterKind kind,
                               double lookahead_s);

struct ConverterOutput {
  JointVectord goal_rad;            // goal positions to send (n)
  JointVectord achieved_torque_nm;  // torque eq. (4) gives for the clamped goal (n)
  Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, plant::kMaxJoints, 1> saturated;  // band clamp hit
  Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, plant::kMaxJoints, 1> at_limit;   // joint limit hit
};

// Converts desired torques (n) at measured q, q̇ (n) into goals. `acceleration_rad_s2` (n) is
// the acceleration the controller expects (used by the dynamic converter's prediction).
// Noexcept, allocation free; non-finite inputs give the measured position as goal.
void convert_torque(const ConverterParams& p, const JointVectord& torque_nm, const JointVectord& q,
                    const JointVectord& qd, const JointVectord& acceleration_rad_s2,
                    ConverterOutput& out) noexcept;

}  // namespace smc::control
