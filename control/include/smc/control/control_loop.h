// The one control loop of the toolkit, shared by the simulation runner (closed_loop.h) and the
// deployment runtime (smc/deploy/runtime.h): each control period it
//   1. passes the servos' reading through the measurement guard (measurement_guard.h),
//   2. steps the controller on the guarded reading and the reference,
//   3. turns the controller's torque into goal positions with the converter (SPEC §3), or takes
//      a kinematic controller's goals as they are,
//   4. clamps the goals to the joint limits and checks they are finite.
// The callers differ only in where the reading comes from (the Bullet plant, a Sync Read) and
// where the goals go (the plant, a Sync Write). Real-time safe: step() is noexcept and
// allocation free (tests/deploy/runtime_alloc_test.cpp counts every malloc).
#pragma once

#include <string>
#include <vector>

#include "smc/control/controller.h"
#include "smc/control/converter.h"
#include "smc/control/measurement_guard.h"
#include "smc/plant/arm_model.h"
#include "smc/plant/trajectory.h"

namespace smc::control {

using JointMask = Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, plant::kMaxJoints, 1>;

// What the servos reported this period, as the controller is about to see it.
struct LoopMeasurement {
  double time_s = 0.0;          // time of the reading [s] (the controller's clock)
  JointVectord position_rad;    // (n) [rad]; NaN where a servo did not answer
  JointVectord velocity_rad_s;  // (n) [rad/s]; NaN where a servo did not answer
};

// What the loop decided this period (n each).
struct LoopCommand {
  JointVectord goal_rad;               // goal positions to send [rad]
  JointVectord torque_desired_nm;      // τ_d the controller asked for [N·m] (0: kinematic, fault)
  JointVectord torque_achieved_nm;     // τ eq. (4) gives for the sent goal [N·m] (0: kinematic)
  JointVectord sliding_rad;            // sliding variable s [rad] (0 where the law has none)
  JointVectord switching_gain_rad_s2;  // K̂ (adaptive) or fixed switching gain [rad/s²]
  JointMask converter_saturated;       // the converter clamped |q_cmd − q| to its band
  JointMask at_limit;                  // the goal was clamped to a joint limit
};

enum class LoopStatus {
  kOk,             // goals from a clean reading
  kRepaired,       // goals computed; the guard replaced some readings by its prediction
  kFault,          // the guard faulted (fault() says why): the goal holds the last good position
  kNonFiniteGoal,  // the controller's goal was not finite: the goal holds the measured position
};

// True for the statuses after which the caller must stop (hold or switch off).
inline bool is_stop(LoopStatus s) {
  return s == LoopStatus::kFault || s == LoopStatus::kNonFiniteGoal;
}

class ControlLoop {
 public:
  // `controller` is used, not owned (it must outlive the loop). `converter` is used when the
  // controller outputs torques (validated then; its joint count must be the arm's). Goals are
  // clamped to the joint limits of `arm`. Throws std::invalid_argument naming what is wrong.
  ControlLoop(const plant::ArmModel& arm, Controller& controller, ConverterParams converter,
              double control_period_s, const GuardOptions& guard = {});

  // Starts a run at a trusted state q, q̇ (n each): the controller, the guard and the torque
  // memory of the TDE are cleared.
  void reset(const JointVectord& q, const JointVectord& qd);

  // One control period: guards `measurement` in place (replaced readings are the guard's
  // prediction afterwards), steps the controller on it and `reference`, converts, clamps and
  // fills `command`. Once the guard faulted every later call returns kFault too.
  LoopStatus step(const plant::TrajectorySample& reference, LoopMeasurement& measurement,
                  LoopCommand& command) noexcept;

  // The guard's fault as a sentence (empty without one). Allocates: not in the real-time path.
  std::string fault() const { return guard_.fault(); }
  long replaced_readings() const { return guard_.replaced_readings(); }

 private:
  int n_;
  Controller& controller_;
  ConverterParams converter_;
  JointVectord lower_rad_, upper_rad_;  // joint limits (n)
  MeasurementGuard guard_;
  ControlInput in_;
  ControlOutput out_;
  ConverterOutput conv_;
};

}  // namespace smc::control
