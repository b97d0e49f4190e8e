#include "smc/control/measurement_guard.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace smc::control {

void GuardOptions::validate() const {
  auto bad = [](const char* field, double v, const char* expected) {
    throw std::invalid_argument(
        fmt::format("GuardOptions.{} = {}, expected {}", field, v, expected));
  };
  if (!(spike_rad > 0.0)) bad("spike_rad", spike_rad, "> 0 rad");
  if (!(max_speed_rad_s > 0.0)) bad("max_speed_rad_s", max_speed_rad_s, "> 0 rad/s");
  if (max_bad_cycles < 1) bad("max_bad_cycles", max_bad_cycles, ">= 1");
  if (!(frozen_s > 0.0)) bad("frozen_s", frozen_s, "> 0 s");
  if (!(frozen_motion_rad > 0.0)) bad("frozen_motion_rad", frozen_motion_rad, "> 0 rad");
}

MeasurementGuard::MeasurementGuard(std::vector<std::string> joint_names, double period_s,
                                   const GuardOptions& options)
    : names_(std::move(joint_names)), period_s_(period_s), options_(options) {
  options_.validate();
  if (!(period_s_ > 0.0)) throw std::invalid_argument("MeasurementGuard: period expected > 0 s");
  const int n = static_cast<int>(names_.size());
  reset(JointVectord::Zero(n), JointVectord::Zero(n));
}

void MeasurementGuard::reset(const JointVectord& q, const JointVectord& qd) {
  const int n = static_cast<int>(names_.size());
  last_q_ = q;
  last_qd_ = qd;
  bad_run_.setZero(n);
  frozen_value_.setConstant(n, NAN);
  frozen_ref_start_.setZero(n);
  frozen_time_s_.setZero(n);
  frozen_ref_motion_.setZero(n);
  frozen_after_motion_s_.setZero(n);
  fault_ = GuardFault{};
}

namespace {
const char* reason_text(RejectReason r) {
  switch (r) {
    case RejectReason::kNotFinite:
      return "not finite";
    case RejectReason::kTooFast:
      return "faster than the servo can turn";
    case RejectReason::kSpike:
      return "a jump beyond the spike limit";
    case RejectReason::kNone:
      break;
  }
  return "";
}
}  // namespace

std::string MeasurementGuard::fault() const {
  const auto joint = [&] { return names_[static_cast<size_t>(fault_.joint)]; };
  switch (fault_.kind) {
    case GuardFaultKind::kRejectedInARow:
      return fmt::format("joint {}: {} readings in a row rejected (last: {})", joint(),
                         fault_.rejected_in_a_row, reason_text(fault_.last_reason));
    case GuardFaultKind::kFrozen:
      return fmt::format(
          "joint {}: reading unchanged for {:.2f} s while the reference moved {:.3f} rad "
          "(frozen sensor or blocked joint)",
          joint(), fault_.frozen_s, fault_.reference_motion_rad);
    case GuardFaultKind::kNone:
      break;
  }
  return {};
}

MeasurementGuard::Verdict MeasurementGuard::check(JointVectord& q, JointVectord& qd,
                                                  const JointVectord& q_ref) noexcept {
  Verdict verdict = Verdict::kOk;
  const int n = static_cast<int>(names_.size());
  const bool faulted_before = fault_.kind != GuardFaultKind::kNone;
  for (int j = 0; j < n; ++j) {
    const double predicted = last_q_[j] + period_s_ * last_qd_[j];
    RejectReason why = RejectReason::kNone;
    if (!std::isfinite(q[j]) || !std::isfinite(qd[j])) {
      why = RejectReason::kNotFinite;
    } else if (std::abs(qd[j]) > options_.max_speed_rad_s) {
      why = RejectReason::kTooFast;
    } else if (std::abs(q[j] - predicted) >
               options_.spike_rad + bad_run_[j] * period_s_ * options_.max_speed_rad_s) {
      // (after replaced readings the prediction is older: the joint may be as far from it
      // as the servo can turn in that time)
      why = RejectReason::kSpike;
    }
    const bool rejected = why != RejectReason::kNone;
    if (rejected) {
      q[j] = predicted;
      qd[j] = last_qd_[j];
      ++replaced_;
      if (verdict == Verdict::kOk) verdict = Verdict::kRepaired;
      if (++bad_run_[j] >= options_.max_bad_cycles && fault_.kind == GuardFaultKind::kNone) {
        fault_.kind = GuardFaultKind::kRejectedInARow;
        fault_.joint = j;
        fault_.rejected_in_a_row = bad_run_[j];
        fault_.last_reason = why;
        verdict = Verdict::kFault;
      }
    } else {
      bad_run_[j] = 0;
    }
    last_q_[j] = q[j];
    last_qd_[j] = qd[j];
    // Frozen: the reading has not changed by a single bit while the reference moved.
    if (!rejected && q[j] == frozen_value_[j]) {
      frozen_time_s_[j] += period_s_;
      frozen_ref_motion_[j] =
          std::max(frozen_ref_motion_[j], std::abs(q_ref[j] - frozen_ref_start_[j]));
      // The clock runs from when the reference has moved far enough: a joint that rested
      // while its reference rested, then sees a step, has frozen_s to start moving.
      if (frozen_ref_motion_[j] >= options_.frozen_motion_rad) {
        frozen_after_motion_s_[j] += period_s_;
      }
      if (frozen_after_motion_s_[j] >= options_.frozen_s && fault_.kind == GuardFaultKind::kNone) {
        fault_.kind = GuardFaultKind::kFrozen;
        fault_.joint = j;
        fault_.frozen_s = frozen_time_s_[j];
        fault_.reference_motion_rad = frozen_ref_motion_[j];
        verdict = Verdict::kFault;
      }
    } else if (!rejected) {
      frozen_value_[j] = q[j];
      frozen_ref_start_[j] = q_ref[j];
      frozen_time_s_[j] = 0.0;
      frozen_ref_motion_[j] = 0.0;
      frozen_after_motion_s_[j] = 0.0;
    }
  }
  if (faulted_before || fault_.kind != GuardFaultKind::kNone) verdict = Verdict::kFault;
  return verdict;
}

}  // namespace smc::control
