// Controller + converter step for 6 joints (target ≤ 300 ns median on one core): the
// fixed-size ABNFTSMC-TDE core, the same through the Controller interface (dynamic size), and
// the baselines, each followed by the dynamic converter.
//   build/release/bench/control_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "smc/control/abnftsmc.h"
#include "smc/control/controller.h"
#include "smc/control/converter.h"

namespace {

using namespace smc::control;
constexpr int kN = 6;

// Precomputed measurement sequence, so that the loop measures the step and not the inputs.
struct Inputs {
  std::vector<JointVectord> q, qd;
  Inputs() {
    for (int k = 0; k < 1024; ++k) {
      JointVectord a(kN), b(kN);
      for (int i = 0; i < kN; ++i) {
        a[i] = 0.01 * std::sin(0.01 * k + i);
        b[i] = 0.1 * std::cos(0.01 * k + i);
      }
      q.push_back(a);
      qd.push_back(b);
    }
  }
};
const Inputs& inputs() {
  static const Inputs table;
  return table;
}

const smc::plant::RobotDescription& arm6() {
  static const smc::plant::RobotDescription robot = smc::plant::load_robot("arm6");
  return robot;
}

void BM_AbnftsmcFixed6PlusConverter(benchmark::State& state) {
  const GainSet defaults = default_gains("abnftsmc", arm6());
  AbnftsmcGains<kN> g;
  auto set = [&](Vec<kN>& v, const char* name) {
    const auto& d = defaults.at(name);
    for (int i = 0; i < kN; ++i) v[i] = d.size() == 1 ? d[0] : d[i];
  };
  set(g.lambda1, "lambda1");
  set(g.lambda2, "lambda2");
  set(g.gamma1, "gamma1");
  set(g.gamma2, "gamma2");
  set(g.k_r, "k_r");
  set(g.phi, "phi");
  set(g.rho, "rho");
  set(g.epsilon, "epsilon");
  set(g.sigma, "sigma");
  set(g.k_min, "k_min");
  set(g.k_max, "k_max");
  set(g.m_bar, "m_bar");
  g.accel_filter_hz = 40.0;
  g.validate();
  const ConverterParams conv = make_converter(arm6(), ConverterKind::kDynamic, 0.003);
  AbnftsmcState<kN> s;
  s.reset(g, Vec<kN>::Zero());
  ControlInputN<kN> in;
  in.q_d = in.qd_d = in.qdd_d = in.q = in.qd = in.previous_torque_nm = in.previous_saturated =
      Vec<kN>::Zero();
  AbnftsmcOutput<kN> out;
  ConverterOutput cout;
  JointVectord q(kN), qd(kN), acc(kN), tau(kN);
  const double alpha = lowpass_alpha(g.accel_filter_hz, 0.002);
  const Inputs& table = inputs();
  size_t k = 0;
  for (auto _ : state) {
    const size_t idx = k++ & 1023;
    in.q = table.q[idx].head<kN>();
    in.qd = table.qd[idx].head<kN>();
    abnftsmc_step<kN>(g, 0.002, alpha, in, s, out);
    for (int i = 0; i < kN; ++i) {
      q[i] = in.q[i];
      qd[i] = in.qd[i];
      tau[i] = out.torque_nm[i];
      acc[i] = (out.torque_nm[i] - out.n_hat[i]) / g.m_bar[i];
    }
    convert_torque(conv, tau, q, qd, acc, cout);
    in.previous_torque_nm = cout.achieved_torque_nm.head<kN>();
    benchmark::DoNotOptimize(cout.goal_rad.data());
  }
}
BENCHMARK(BM_AbnftsmcFixed6PlusConverter);

void BM_ControllerInterfacePlusConverter(benchmark::State& state, const std::string& name) {
  auto controller = make_controller(name, arm6(), {}, 0.002);
  const ConverterParams conv = make_converter(arm6(), ConverterKind::kDynamic, 0.003);
  ControlInput in;
  in.q_d = in.qd_d = in.qdd_d = in.q = in.qd = in.previous_torque_nm = JointVectord::Zero(kN);
  controller->reset(in.q, in.qd);
  ControlOutput out;
  ConverterOutput cout;
  const Inputs& table = inputs();
  size_t k = 0;
  for (auto _ : state) {
    const size_t idx = k++ & 1023;
    in.q = table.q[idx];
    in.qd = table.qd[idx];
    controller->step(in, out);
    convert_torque(conv, out.torque_nm, in.q, in.qd, out.expected_acceleration_rad_s2, cout);
    in.previous_torque_nm = cout.achieved_torque_nm;
    benchmark::DoNotOptimize(cout.goal_rad.data());
  }
}
BENCHMARK_CAPTURE(BM_ControllerInterfacePlusConverter, abnftsmc, std::string("abnftsmc"));
BENCHMARK_CAPTURE(BM_ControllerInterfacePlusConverter, tdc, std::string("tdc"));
BENCHMARK_CAPTURE(BM_ControllerInterfacePlusConverter, ntsm_tde, std::string("ntsm-tde"));
BENCHMARK_CAPTURE(BM_ControllerInterfacePlusConverter, smc, std::string("smc"));
BENCHMARK_CAPTURE(BM_ControllerInterfacePlusConverter, computed_torque,
                  std::string("computed-torque"));

}  // namespace

BENCHMARK_MAIN();

namespace {
void BM_DynamicConverter6(benchmark::State& state) {
  const ConverterParams conv = make_converter(arm6(), ConverterKind::kDynamic, 0.003);
  JointVectord qd = JointVectord::Zero(kN), tau = JointVectord::Zero(kN),
               acc = JointVectord::Zero(kN);
  ConverterOutput cout;
  const Inputs& table = inputs();
  size_t k = 0;
  for (auto _ : state) {
    const size_t idx = k++ & 1023;
    tau = 5.0 * table.qd[idx];
    convert_torque(conv, tau, table.q[idx], qd, acc, cout);
    benchmark::DoNotOptimize(cout.goal_rad.data());
  }
}
BENCHMARK(BM_DynamicConverter6);
}  // namespace
