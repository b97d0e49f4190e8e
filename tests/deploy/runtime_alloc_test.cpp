// The real-time path allocates nothing once the loop runs: the deployment runtime's periods
// (Sync Read, ControlLoop step, Sync Write, log row, timing) against the virtual bus, and the
// control loop of every controller, with guarded, repaired and faulted readings. Counted on the
// loop's thread with malloc itself replaced (tests/support/alloc_counter.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "alloc_counter.h"
#include "smc/control/control_loop.h"
#include "smc/control/gains_file.h"
#include "smc/deploy/runtime.h"
#include "smc/dxl/serial_port.h"
#include "smc/dxl/virtual_bus.h"

namespace smc {
namespace {

using plant::JointVectord;

// The counter sees what it must (so that a zero below means something).
TEST(RuntimeAllocation, TheCounterSeesNewMallocAndContainers) {
  long with_new = 0, with_malloc = 0, with_vector = 0;
  {
    const test::CountAllocations counting;
    delete new volatile int(1);
    with_new = counting.count();
    void* volatile p = std::malloc(16);
    std::free(p);
    with_malloc = counting.count() - with_new;
    std::vector<double> v;
    v.push_back(1.0);
    with_vector = counting.count() - with_new - with_malloc;
  }
  EXPECT_GE(with_new, 1);  // (operator new and the malloc behind it may both count)
  EXPECT_EQ(with_malloc, test::counts_malloc() ? 1 : 0);
  EXPECT_GE(with_vector, 1);
}

TEST(RuntimeAllocation, TheDeploymentLoopAllocatesNothing) {
  const control::GainFile gains = control::load_gain_file(std::string(SMC_SOURCE_DIR) +
                                                          "/tune/gains/cool3-abnftsmc.gains.yaml");
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const plant::PlantModel model(robot, plant::PlantOptions{});
  dxl::VirtualBus bus(model, dxl::VirtualBusOptions{});
  dxl::Pty pty = dxl::open_pty();
  std::atomic<bool> serving_stop{false};
  std::thread server([&] { bus.serve(pty.master_fd, serving_stop); });

  deploy::DeployOptions o;
  o.port = pty.slave_path;
  o.duration_s = 2.0;
  o.timeout_budget = 25;  // a loaded machine may miss replies: that path must not allocate either
  deploy::Runtime runtime(gains, robot, o);
  runtime.start();
  const std::atomic<bool> stop{false};
  long periods = 0, allocations = 0;
  {
    const test::CountAllocations counting;
    while (runtime.step(stop)) ++periods;
    allocations = counting.count();
  }
  const deploy::DeploySummary s = runtime.finish();
  serving_stop = true;
  server.join();
  ::close(pty.master_fd);
  std::printf("[ info ] %ld of %ld periods (%s), %ld allocations in the loop (malloc %s)\n",
              periods, runtime.total_periods(), s.stop_message.c_str(), allocations,
              test::counts_malloc() ? "counted" : "not counted under this sanitizer");
  EXPECT_GT(periods, 100);  // the loop ran (a stop for missed replies still ran the path)
  // A complete run is every period the preallocated buffers were sized for, and no more.
  if (s.stop_reason == deploy::StopReason::kCompleted) {
    EXPECT_EQ(periods, runtime.total_periods());
  } else {
    EXPECT_LT(periods, runtime.total_periods());
  }
  EXPECT_EQ(allocations, 0);
}

class ControlLoopAllocation : public ::testing::TestWithParam<std::string> {};

TEST_P(ControlLoopAllocation, StepAllocatesNothingWithCleanRepairedAndFaultedReadings) {
  const plant::RobotDescription robot = plant::load_robot("arm6");
  auto controller = control::make_controller(GetParam(), robot, {}, 0.002);
  control::ControlLoop loop(robot.arm, *controller,
                            control::make_converter(robot, control::ConverterKind::kDynamic, 0.003),
                            0.002);
  const int n = robot.arm.dof();
  loop.reset(JointVectord::Zero(n), JointVectord::Zero(n));
  plant::TrajectorySample ref{JointVectord::Zero(n), JointVectord::Zero(n), JointVectord::Zero(n)};
  control::LoopMeasurement m{0.0, JointVectord::Zero(n), JointVectord::Zero(n)};
  control::LoopCommand command;
  loop.step(ref, m, command);  // the command's vectors take their size (fixed capacity anyway)
  double sink = 0.0;
  long faults = 0, allocations = 0;
  {
    const test::CountAllocations counting;
    for (int k = 1; k < 1500; ++k) {
      m.time_s = 0.002 * k;
      for (int i = 0; i < n; ++i) {
        ref.position_rad[i] = 0.3 * std::sin(0.01 * k + i);
        m.position_rad[i] = ref.position_rad[i] + 0.01 * std::cos(0.02 * k);
        m.velocity_rad_s[i] = 0.1 * std::sin(0.03 * k);
      }
      if (k % 50 == 0) m.position_rad[1] = NAN;      // repaired by the guard
      if (k > 1200) m.velocity_rad_s[2] = INFINITY;  // ... until it faults
      faults += control::is_stop(loop.step(ref, m, command)) ? 1 : 0;
      sink += command.goal_rad[0];
    }
    allocations = counting.count();
  }
  EXPECT_GT(faults, 0);
  EXPECT_EQ(allocations, 0) << GetParam();
  EXPECT_TRUE(std::isfinite(sink));
}

INSTANTIATE_TEST_SUITE_P(Controllers, ControlLoopAllocation,
                         ::testing::ValuesIn(control::controller_names()));

}  // namespace
}  // namespace smc
