// Why a run on the bus (the deployment runtime, the recorder) ended, as a type: the command
// line maps it to an exit code and the summaries carry its sentence.
#pragma once

namespace smc::deploy {

enum class StopReason {
  kCompleted,         // ran the whole trajectory
  kStoppedByUser,     // the stop flag (Ctrl-C, SIGTERM)
  kMissedReplies,     // a servo missed the time-out budget of replies in a row
  kHardwareError,     // a servo latched a hardware error (torque is switched off)
  kMeasurementFault,  // the measurement guard faulted (docs/control.md, "Faults")
  kNonFiniteGoal,     // the controller produced a goal that is not finite
  kUnstable,          // a joint's goal swung or its PWM stayed saturated beyond the limits
  kJointLimit,        // the recorder: a joint with torque off about to leave its range
};

// A short token for files: "completed", "stopped_by_user", "missed_replies", "hardware_error",
// "measurement_fault", "non_finite_goal", "unstable", "joint_limit".
const char* stop_reason_token(StopReason reason);

// Whether the run ended as the user wanted it (completed or stopped on request): exit 0.
inline bool ended_normally(StopReason reason) {
  return reason == StopReason::kCompleted || reason == StopReason::kStoppedByUser;
}

}  // namespace smc::deploy
