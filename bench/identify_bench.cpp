// The whole-arm identification's inner loop (issue 16): the mass matrix by the
// composite-rigid-body pass against n columns of RNEA, in doubles and in the Jets of the cool3
// previous fit (8 n + 5 = 29 derivatives), and one residual block's Jacobian on a 6 s cool3 log
// (what one Jacobian evaluation of the fit costs per log): the fit's own against the previous.
//   build/release/bench/identify_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
// SMC_BENCH_LOG_S=20 sets the Jacobian benchmark's log length [s] (6 by default).
#include <benchmark/benchmark.h>

#include <ceres/ceres.h>
#include <array>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "arm_cost.h"  // identify/src
#include "arm_rollout.h"
#include "smc/plant/dynamics.h"
#include "smc/plant/plant.h"
#include "smc/plant/recorder.h"
#include "smc/plant/robot_description.h"
#include "smc/plant/trajectory.h"

namespace {

using smc::plant::JointMatrix;
using smc::plant::JointVector;
using Jet = ceres::Jet<double, 29>;

template <typename T>
JointVector<T> posture(int n) {
  JointVector<T> q(n);
  for (int i = 0; i < n; ++i) q[i] = T(0.3 + 0.2 * i);
  return q;
}

template <typename T>
void mass_matrix_loop(benchmark::State& state, const std::string& robot, bool composite) {
  const smc::plant::ArmModel arm = smc::plant::load_robot(robot).arm_with_payload();
  const JointVector<T> q = posture<T>(arm.dof());
  for (auto _ : state) {
    JointMatrix<T> m = composite ? smc::plant::mass_matrix<T>(arm, q)
                                 : smc::plant::detail::mass_matrix_by_columns<T>(arm, q);
    benchmark::DoNotOptimize(m);
  }
}
void BM_MassMatrix(benchmark::State& state, const char* robot, bool composite) {
  mass_matrix_loop<double>(state, robot, composite);
}
void BM_MassMatrixJet29(benchmark::State& state, const char* robot, bool composite) {
  mass_matrix_loop<Jet>(state, robot, composite);
}
BENCHMARK_CAPTURE(BM_MassMatrix, cool3_composite, "cool3", true);
BENCHMARK_CAPTURE(BM_MassMatrix, cool3_columns, "cool3", false);
BENCHMARK_CAPTURE(BM_MassMatrix, arm6_composite, "arm6", true);
BENCHMARK_CAPTURE(BM_MassMatrix, arm6_columns, "arm6", false);
BENCHMARK_CAPTURE(BM_MassMatrixJet29, cool3_composite, "cool3", true);
BENCHMARK_CAPTURE(BM_MassMatrixJet29, cool3_columns, "cool3", false);

// The whole-arm fit's residual block with its Jacobian on a 6 s multi-sine of cool3 recorded on
// the plant (1200 samples, 6000 firmware ticks): the fit's own (detail::ArmCost: 26
// derivatives, the dynamics lifted from small Jets) against the previous code path (Ceres'
// AutoDiffCostFunction of the same rollout, 29 derivatives including the held Stribeck
// velocities, the dynamics in those Jets), side by side.
struct ArmCostCase {
  smc::identify::detail::ArmRolloutSetup setup;
  smc::identify::detail::ArmFitLog log;
  std::vector<double> servo, payload, q0;
  double delay_s = 0.002;
};

ArmCostCase make_arm_cost_case() {
  using namespace smc::identify::detail;
  ArmCostCase t;
  const smc::plant::RobotDescription robot = smc::plant::load_robot("cool3");
  const smc::plant::PlantModel model(robot, smc::plant::PlantOptions{});
  smc::plant::ExcitationSpec spec;
  spec.center_rad = robot.home_rad;
  spec.amplitude_rad = smc::plant::excitation_amplitudes(robot.arm, 0.4, {});
  spec.frequencies_hz = {0.3, 0.7, 1.1};
  spec.duration_s =
      std::getenv("SMC_BENCH_LOG_S") ? std::atof(std::getenv("SMC_BENCH_LOG_S")) : 6.0;
  const smc::plant::ServoLog rec =
      smc::plant::record_open_loop(model, *smc::plant::make_excitation(spec), {});
  const int n = robot.arm.dof();
  t.log = arm_fit_log_of_recording(rec, robot, 0.005);
  t.setup.arm = robot.arm;
  for (int j = 0; j < n; ++j) {
    const smc::plant::ServoModel& s = robot.servos[static_cast<size_t>(j)].servo;
    t.setup.servos.push_back(s);
    const std::vector<double> p = arm_servo_parameters(s);
    t.servo.insert(t.servo.end(), p.begin(), p.end());
    t.setup.arm.joints[static_cast<size_t>(j)].armature_kg_m2 = 0.0;
    t.q0.push_back(t.log.position(j, 0));
  }
  t.setup.payload_joint = robot.payload->joint_index;
  t.setup.payload_inertia_kg_m2 = robot.payload->inertia.inertia_kg_m2;
  const Eigen::Vector3d c = robot.payload->inertia.com_m;
  t.payload = {robot.payload->inertia.mass_kg, c.x(), c.y(), c.z()};
  return t;
}

// The previous residual: the rollout in Ceres' Jets of every parameter block's entries.
struct DirectArmResidual {
  const ArmCostCase* t;
  template <typename T>
  bool operator()(const T* servo, const T* payload, const T* delay, const T* q0, const T* noise,
                  const T* offset, T* r) const {
    using namespace smc::identify::detail;
    std::vector<const T*> blocks;
    for (int j = 0; j < 3; ++j) blocks.push_back(servo + kArmServoParams * j);
    std::vector<T> q(static_cast<size_t>(3 * t->log.samples));
    rollout_arm<T>(t->setup, t->log, blocks, payload, delay[0], q0, q.data(), noise, offset);
    for (size_t i = 0; i < q.size(); ++i) r[i] = q[i] - T(t->log.position_rad[i]);
    return true;
  }
};

// `noise` [rad]: the reading noise block's value (0: continuous readings; > 0: the readings and
// the encoder as expected whole-tick readings, the fit's default with the noise fitted).
void BM_ArmCostJacobian(benchmark::State& state, bool lifted, double noise,
                        int crossing_steps = 8) {
  using namespace smc::identify::detail;
  ArmCostCase t = make_arm_cost_case();
  t.setup.crossing_steps_per_tick = crossing_steps;
  std::unique_ptr<ceres::CostFunction> cost;
  if (lifted) {
    cost.reset(make_arm_cost(3, t.setup, t.log));
  } else {
    cost.reset(new ceres::AutoDiffCostFunction<DirectArmResidual, ceres::DYNAMIC,
                                               3 * kArmServoParams, kArmPayloadParams, 1, 3, 1, 3>(
        new DirectArmResidual{&t}, 3 * t.log.samples));
  }
  const std::array<double, 3> offset{};  // the encoders' position offsets: none
  const double* params[] = {t.servo.data(), t.payload.data(), &t.delay_s,
                            t.q0.data(),    &noise,           offset.data()};
  const size_t m = static_cast<size_t>(3 * t.log.samples);
  std::vector<double> r(m), j0(m * 3 * kArmServoParams), j1(m * kArmPayloadParams), j2(m),
      j3(m * 3), j4(m), j5(m * 3);
  double* jac[] = {j0.data(), j1.data(), j2.data(), j3.data(), j4.data(), j5.data()};
  for (auto _ : state) {
    cost->Evaluate(params, r.data(), jac);
    benchmark::DoNotOptimize(r.data());
    benchmark::DoNotOptimize(j0.data());
  }
  state.counters["ticks"] = 6000;
}
BENCHMARK_CAPTURE(BM_ArmCostJacobian, lifted_30, true, 0.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ArmCostJacobian, lifted_30_whole_tick_readings, true, 1e-4)
    ->Unit(benchmark::kMillisecond);
// One step in the ticks where a joint's friction turns (ArmRolloutSetup::crossing_steps_per_tick
// 1) against the eight of the fit: what integrating them again costs.
BENCHMARK_CAPTURE(BM_ArmCostJacobian, lifted_30_one_step_at_reversals, true, 1e-4, 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ArmCostJacobian, autodiff_direct_33, false, 0.0)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
