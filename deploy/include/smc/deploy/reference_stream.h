// A reference that a program feeds while the runtime runs: the producer (any one thread)
// push()es the latest position, velocity and acceleration; the control loop reads the newest
// complete one every period. Lock-free and allocation-free on both sides (a triple buffer of
// fixed-capacity vectors), so the producer never blocks the loop and the loop never sees a
// half-written sample. Pass it as DeployOptions::trajectory; examples/consumer/stream_reference.cpp
// shows a program driving an arm with it.
#pragma once

#include <array>
#include <atomic>

#include "smc/plant/arm_model.h"
#include "smc/plant/trajectory.h"

namespace smc::deploy {

class ReferenceStream : public plant::Trajectory {
 public:
  // `start` is the reference until the first push (the runtime moves there first); the stream
  // lasts `duration_s`. Pushed positions are clamped to `arm`'s joint limits, which the runtime
  // checks against the servos' ranges before it starts (it cannot know a stream's future).
  ReferenceStream(const plant::ArmModel& arm, const plant::JointVectord& start, double duration_s);

  // Producer: publishes `sample` (n values each; positions are clamped to the joint limits).
  // Wait-free.
  void push(const plant::TrajectorySample& sample) noexcept;
  // Producer or anyone: how many samples have been pushed.
  long pushed() const noexcept { return pushed_.load(std::memory_order_relaxed); }

  int dof() const override { return n_; }
  double duration_s() const override { return duration_s_; }
  // Consumer (the control loop): the newest pushed sample, whatever `t_s` (the producer owns
  // the timing); `start` held with zero velocity before the first push.
  void sample(double t_s, plant::TrajectorySample& out) const override;

 private:
  int n_;
  double duration_s_;
  plant::JointVectord lower_, upper_;
  plant::JointVectord last_position_;  // the producer's: the last finite position per joint
  // Triple buffer: the producer writes slots_[back_], then swaps it with the middle slot; the
  // consumer swaps its front with the middle when a fresh one is there.
  mutable std::array<plant::TrajectorySample, 3> slots_;
  mutable std::atomic<int> middle_{1};  // slot index | kFresh
  int back_ = 2;                        // the producer's
  mutable int front_ = 0;               // the consumer's
  std::atomic<long> pushed_{0};
  static constexpr int kFresh = 4;
};

}  // namespace smc::deploy
