// A plant step allocates nothing: the global allocator and Bullet's are replaced by counting
// ones, and a run of steps with servos, friction, noise and latency on must not touch them.
#include <LinearMath/btAlignedAllocator.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "smc/plant/plant.h"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};

void* bullet_alloc(size_t size) {
  if (g_counting) ++g_allocations;
  return std::malloc(size);
}
void bullet_free(void* p) {
  std::free(p);
}
void* bullet_aligned_alloc(size_t size, int alignment) {
  if (g_counting) ++g_allocations;
  return std::aligned_alloc(static_cast<size_t>(alignment),
                            (size + static_cast<size_t>(alignment) - 1) /
                                static_cast<size_t>(alignment) * static_cast<size_t>(alignment));
}
}  // namespace

void* operator new(size_t size) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, size_t) noexcept {
  std::free(p);
}

namespace smc::plant {
namespace {

class StepAllocation : public ::testing::TestWithParam<const char*> {};

TEST_P(StepAllocation, StepAndMeasurementAllocateNothing) {
  btAlignedAllocSetCustom(bullet_alloc, bullet_free);
  btAlignedAllocSetCustomAligned(bullet_aligned_alloc, bullet_free);
  PlantOptions o;
  o.position_noise_rad = 0.001;
  o.velocity_noise_rad_s = 0.01;
  o.bus_latency_s = 0.004;
  o.substeps_per_tick = 2;
  const PlantModel model(load_robot(GetParam()), o);
  {
    Plant plant(model);
    JointVectord goal = plant.position_rad();
    for (int k = 0; k < 10; ++k) plant.step();  // warm-up: Bullet sizes its scratch arrays
    g_allocations = 0;
    g_counting = true;
    double sink = 0.0;
    for (int k = 0; k < 2000; ++k) {
      goal[0] = 0.3 * std::sin(0.002 * k);
      plant.set_goal_positions(goal);
      plant.step();
      sink += plant.measurement().position_rad[0];
    }
    plant.set_torque_enabled(0, false);
    for (int k = 0; k < 500; ++k) plant.step();
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << "allocations during " << GetParam() << " steps";
    EXPECT_TRUE(std::isfinite(sink));
  }  // the plant is freed by the allocator that made it
  btAlignedAllocSetCustom(nullptr, nullptr);
  btAlignedAllocSetCustomAligned(nullptr, nullptr);
}

INSTANTIATE_TEST_SUITE_P(Presets, StepAllocation, ::testing::Values("pendulum1", "cool3", "arm6"));

}  // namespace
}  // namespace smc::plant

// The controllers and the converter: one control period allocates nothing either.
#include "smc/control/controller.h"
#include "smc/control/converter.h"

namespace smc::control {
namespace {

class ControlStepAllocation : public ::testing::TestWithParam<std::string> {};

TEST_P(ControlStepAllocation, ControllerAndConverterStepAllocateNothing) {
  const plant::RobotDescription robot = plant::load_robot("arm6");
  auto controller = make_controller(GetParam(), robot, {}, 0.002);
  const ConverterParams conv = make_converter(robot, ConverterKind::kDynamic, 0.003);
  const int n = robot.arm.dof();
  ControlInput in;
  in.q_d = in.qd_d = in.qdd_d = in.q = in.qd = in.previous_torque_nm = in.previous_saturated =
      JointVectord::Zero(n);
  controller->reset(in.q, in.qd);
  ControlOutput out;
  ConverterOutput cout;
  controller->step(in, out);  // outputs sized once
  convert_torque(conv, out.torque_nm, in.q, in.qd, out.expected_acceleration_rad_s2, cout);
  g_allocations = 0;
  g_counting = true;
  double sink = 0.0;
  for (int k = 0; k < 1000; ++k) {
    for (int i = 0; i < n; ++i) {
      in.q_d[i] = 0.3 * std::sin(0.01 * k + i);
      in.q[i] = in.q_d[i] + 0.01 * std::cos(0.02 * k);
      in.qd[i] = 0.1 * std::sin(0.03 * k);
    }
    controller->step(in, out);
    convert_torque(conv, out.torque_nm, in.q, in.qd, out.expected_acceleration_rad_s2, cout);
    in.previous_torque_nm = cout.achieved_torque_nm;
    sink += cout.goal_rad[0];
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0) << GetParam();
  EXPECT_TRUE(std::isfinite(sink));
}

INSTANTIATE_TEST_SUITE_P(Controllers, ControlStepAllocation,
                         ::testing::ValuesIn(controller_names()));

}  // namespace
}  // namespace smc::control
