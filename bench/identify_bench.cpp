// The whole-arm identification's inner loop (issue 16): the mass matrix by the
// composite-rigid-body pass against n columns of RNEA, in doubles and in the Jets of the cool3
// fit (8 n + 5 = 29 derivatives), and one free rollout of a 6 s cool3 log with those Jets (what
// one Jacobian evaluation of the fit costs per log).
//   build/release/bench/identify_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include <string>
#include <vector>

#include "arm_rollout.h"  // identify/src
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

// One Jet rollout of a 6 s multi-sine of cool3 on the plant (1200 samples, 6000 firmware ticks).
void BM_ArmRolloutJet(benchmark::State& state) {
  using namespace smc::identify::detail;
  const smc::plant::RobotDescription robot = smc::plant::load_robot("cool3");
  const smc::plant::PlantModel model(robot, smc::plant::PlantOptions{});
  smc::plant::ExcitationSpec spec;
  spec.center_rad = robot.home_rad;
  spec.amplitude_rad = smc::plant::excitation_amplitudes(robot.arm, 0.4, {});
  spec.frequencies_hz = {0.3, 0.7, 1.1};
  spec.duration_s = 6.0;
  const smc::plant::ServoLog rec =
      smc::plant::record_open_loop(model, *smc::plant::make_excitation(spec), {});
  const int n = robot.arm.dof();
  ArmFitLog log;
  log.samples = static_cast<int>(rec.size());
  ArmRolloutSetup setup;
  setup.arm = robot.arm;
  std::vector<std::vector<Jet>> servo;
  for (int j = 0; j < n; ++j) {
    const smc::plant::JointChannels& c = rec.joints[static_cast<size_t>(j)];
    log.goal_rad.insert(log.goal_rad.end(), c.goal_rad.begin(), c.goal_rad.end());
    log.position_rad.insert(log.position_rad.end(), c.position_rad.begin(), c.position_rad.end());
    log.supply_v.insert(log.supply_v.end(), c.supply_voltage_v.begin(), c.supply_voltage_v.end());
    log.torque_on.insert(log.torque_on.end(), c.torque_enable.begin(), c.torque_enable.end());
    log.velocity0_rad_s.push_back(c.velocity_rad_s[0]);
    const smc::plant::ServoModel& s = robot.servos[static_cast<size_t>(j)].servo;
    setup.servos.push_back(s);
    log.kp.push_back(s.firmware.p_gain_raw);
    const double kt = s.motor.torque_constant_nm_per_a, r = s.motor.resistance_ohm;
    const auto& f = s.motor.friction;
    servo.push_back({Jet(kt / r, 0), Jet(kt * kt / r, 1), Jet(s.motor.armature_kg_m2, 2),
                     Jet(f.coulomb_nm, 3), Jet(f.static_nm - f.coulomb_nm, 4),
                     Jet(f.stribeck_velocity_rad_s), Jet(f.viscous_nm_s_per_rad, 6)});
    setup.arm.joints[static_cast<size_t>(j)].armature_kg_m2 = 0.0;
  }
  setup.payload_joint = robot.payload->joint_index;
  setup.payload_inertia_kg_m2 = robot.payload->inertia.inertia_kg_m2;
  const Eigen::Vector3d c = robot.payload->inertia.com_m;
  const std::vector<Jet> payload = {Jet(robot.payload->inertia.mass_kg, 21), Jet(c.x(), 22),
                                    Jet(c.y(), 23), Jet(c.z(), 24)};
  std::vector<const Jet*> blocks;
  for (const auto& s : servo) blocks.push_back(s.data());
  std::vector<Jet> q0;
  for (int j = 0; j < n; ++j) q0.push_back(Jet(log.position(j, 0), 26 + j));
  std::vector<Jet> out(static_cast<size_t>(n * log.samples));
  for (auto _ : state) {
    rollout_arm<Jet>(setup, log, blocks, payload.data(), Jet(0.002, 25), q0.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["ticks"] = 6000;
}
BENCHMARK(BM_ArmRolloutJet)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
