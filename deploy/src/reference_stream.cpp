#include "smc/deploy/reference_stream.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace smc::deploy {

ReferenceStream::ReferenceStream(const plant::ArmModel& arm, const plant::JointVectord& start,
                                 double duration_s)
    : n_(arm.dof()), duration_s_(duration_s) {
  if (start.size() != n_) throw std::invalid_argument("ReferenceStream: start has the wrong size");
  if (!(duration_s > 0.0 && std::isfinite(duration_s)))
    throw std::invalid_argument("ReferenceStream: duration_s must be > 0");
  lower_.resize(n_);
  upper_.resize(n_);
  for (int j = 0; j < n_; ++j) {
    lower_[j] = arm.joints[static_cast<size_t>(j)].lower_rad;
    upper_[j] = arm.joints[static_cast<size_t>(j)].upper_rad;
    if (!(start[j] >= lower_[j] && start[j] <= upper_[j]))
      throw std::invalid_argument("ReferenceStream: start outside the joint limits");
  }
  last_position_ = start;
  for (plant::TrajectorySample& s : slots_) {
    s.position_rad = start;
    s.velocity_rad_s = s.acceleration_rad_s2 = plant::JointVectord::Zero(n_);
  }
}

void ReferenceStream::push(const plant::TrajectorySample& in) noexcept {
  plant::TrajectorySample& s = slots_[static_cast<size_t>(back_)];
  for (int j = 0; j < n_; ++j) {
    const bool ok = j < in.position_rad.size() && std::isfinite(in.position_rad[j]);
    if (ok) last_position_[j] = std::clamp(in.position_rad[j], lower_[j], upper_[j]);
    s.position_rad[j] = last_position_[j];  // a non-finite value keeps the last pushed one
    s.velocity_rad_s[j] = j < in.velocity_rad_s.size() && std::isfinite(in.velocity_rad_s[j])
                              ? in.velocity_rad_s[j]
                              : 0.0;
    s.acceleration_rad_s2[j] =
        j < in.acceleration_rad_s2.size() && std::isfinite(in.acceleration_rad_s2[j])
            ? in.acceleration_rad_s2[j]
            : 0.0;
  }
  back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & ~kFresh;
  pushed_.fetch_add(1, std::memory_order_relaxed);
}

void ReferenceStream::sample(double /*t_s*/, plant::TrajectorySample& out) const {
  if (middle_.load(std::memory_order_acquire) & kFresh) {
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & ~kFresh;
  }
  const plant::TrajectorySample& s = slots_[static_cast<size_t>(front_)];
  out.position_rad = s.position_rad;
  out.velocity_rad_s = s.velocity_rad_s;
  out.acceleration_rad_s2 = s.acceleration_rad_s2;
}

}  // namespace smc::deploy
