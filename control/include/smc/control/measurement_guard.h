// What stands between the servos' readings and the controller: a reading that is not finite,
// faster than the servo can turn, or a spike far from where the joint can be is replaced by
// the prediction from the last good one (held velocity); too many in a row, or a sensor
// frozen while the reference moves, is a fault: the caller stops safely (docs/control.md,
// "Faults"). Used by the simulation runner and the deployment runtime alike.
#pragma once

#include <string>
#include <vector>

#include "smc/plant/types.h"

namespace smc::control {

using plant::JointVectord;

struct GuardOptions {
  // |reading − prediction| beyond spike_rad + k·L·max_speed_rad_s is an outlier, k the
  // readings replaced in a row before it (the prediction ages).
  double spike_rad = 0.25;        // [rad]
  double max_speed_rad_s = 30.0;  // |q̇| beyond this is not a reading [rad/s]
  int max_bad_cycles = 5;         // consecutive replaced readings of a joint before a fault
  // A reading unchanged (bit for bit) for frozen_s after the reference has moved
  // frozen_motion_rad from where it was when the reading froze is a fault.
  double frozen_s = 0.3;           // [s]
  double frozen_motion_rad = 0.1;  // [rad]

  void validate() const;  // throws std::invalid_argument naming the field
};

// Why the guard faulted (kNone: it has not).
enum class GuardFaultKind { kNone, kRejectedInARow, kFrozen };
// Why one reading was rejected.
enum class RejectReason { kNone, kNotFinite, kTooFast, kSpike };

// A guard fault, as data: recorded in the real-time path, formatted by describe() outside it.
struct GuardFault {
  GuardFaultKind kind = GuardFaultKind::kNone;
  int joint = -1;                                  // index of the joint that faulted
  int rejected_in_a_row = 0;                       // kRejectedInARow: readings replaced in a row
  RejectReason last_reason = RejectReason::kNone;  // kRejectedInARow: the last one's reason
  double frozen_s = 0.0;              // kFrozen: how long the reading was unchanged [s]
  double reference_motion_rad = 0.0;  // kFrozen: how far the reference moved [rad]
};

class MeasurementGuard {
 public:
  enum class Verdict { kOk, kRepaired, kFault };

  MeasurementGuard(std::vector<std::string> joint_names, double period_s,
                   const GuardOptions& options = {});

  // Starts from a trusted state (both finite).
  void reset(const JointVectord& q, const JointVectord& qd);

  // Checks one period's reading `q`, `qd` against the reference position `q_ref`; repairs
  // rejected joints in place (the result is always finite). kFault: fault() says why; the
  // values are still the last prediction. Real-time safe: noexcept, allocation free.
  Verdict check(JointVectord& q, JointVectord& qd, const JointVectord& q_ref) noexcept;

  // The fault as a sentence naming the joint ("joint elbow: 5 readings in a row rejected (last:
  // not finite)"); empty while there is none. Allocates: not for the real-time path.
  std::string fault() const;
  long replaced_readings() const { return replaced_; }  // joint-periods replaced so far

 private:
  using JointVectori = Eigen::Matrix<int, Eigen::Dynamic, 1, 0, plant::kMaxJoints, 1>;
  std::vector<std::string> names_;
  double period_s_;
  GuardOptions options_;
  JointVectord last_q_, last_qd_;
  JointVectori bad_run_;
  JointVectord frozen_value_, frozen_ref_start_, frozen_time_s_, frozen_ref_motion_;
  JointVectord frozen_after_motion_s_;  // frozen time since the reference moved far enough
  long replaced_ = 0;
  GuardFault fault_;
};

}  // namespace smc::control
