// ABNFTSMC-TDE (SPEC §4): nonsingularity, a seeded sweep of random states and admissible gains,
// fixed-size and dynamic-size agreement, TDE exactness, sliding-surface convergence, and
// refusal of gains that violate the constraints.
#include "smc/control/abnftsmc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace smc::control {
namespace {

template <int N>
AbnftsmcGains<N> gains(int n) {
  AbnftsmcGains<N> g;
  auto fill = [&](Vec<N>& v, double x) { v = Vec<N>::Constant(n, x); };
  fill(g.lambda1, 2.0);
  fill(g.lambda2, 0.05);
  fill(g.gamma1, 1.8);
  fill(g.gamma2, 1.5);
  fill(g.k_r, 200.0);
  fill(g.phi, 0.01);
  fill(g.rho, 5000.0);
  fill(g.epsilon, 0.002);
  fill(g.sigma, 1.0);
  fill(g.k_min, 20.0);
  fill(g.k_max, 40.0);
  fill(g.m_bar, 0.01);
  g.accel_filter_hz = 40.0;
  return g;
}

template <int N>
ControlInputN<N> zero_sample(int n) {
  ControlInputN<N> s;
  s.q_d = s.qd_d = s.qdd_d = s.q = s.qd = s.previous_torque_nm = s.previous_saturated =
      Vec<N>::Zero(n);
  return s;
}

TEST(Abnftsmc, FiniteOutputAtZeroErrorAndZeroErrorRate) {
  const auto g = gains<3>(3);
  AbnftsmcState<3> state;
  state.reset(g, Vec<3>::Zero());
  ControlInputN<3> in = zero_sample<3>(3);
  in.qdd_d << 1.0, -2.0, 0.5;
  in.previous_torque_nm << 0.3, -0.1, 0.0;
  AbnftsmcOutput<3> out;
  abnftsmc_step<3>(g, 0.002, lowpass_alpha(g.accel_filter_hz, 0.002), in, state, out);
  ASSERT_TRUE(out.torque_nm.allFinite());
  EXPECT_EQ(out.sliding, Vec<3>::Zero());
  // e = ė = 0: u = q̈_d, and with no velocity change N̂ = τ(t − L), so τ = M̄ q̈_d + τ(t − L).
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(out.torque_nm[i], g.m_bar[i] * in.qdd_d[i] + in.previous_torque_nm[i]);
  }
  // Also exactly on the singular points of the backstepping virtual control: e = 0, ė ≠ 0 and
  // e ≠ 0, ė = 0.
  in.qd << 1e-300, -1e-12, 0.0;
  in.q << 0.0, 0.0, 1e-300;
  abnftsmc_step<3>(g, 0.002, 1.0, in, state, out);
  EXPECT_TRUE(out.torque_nm.allFinite());
}

TEST(Abnftsmc, SeededSweepOfStatesAndGainsGivesFiniteBoundedOutputs) {
  std::mt19937_64 rng(20261213);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  auto log_uniform = [&](double lo, double hi) {
    return std::exp(uniform(std::log(lo), std::log(hi)));
  };
  constexpr int kJoints = 6;
  constexpr int kCases = 100000;
  int checked = 0;
  for (int c = 0; c < kCases / kJoints + 1; ++c) {
    AbnftsmcGains<kJoints> g = gains<kJoints>(kJoints);
    for (int i = 0; i < kJoints; ++i) {
      g.gamma2[i] = uniform(1.0 + 1e-6, 2.0 - 1e-6);
      g.gamma1[i] = g.gamma2[i] + uniform(1e-6, 2.0);
      g.lambda1[i] = log_uniform(1e-3, 1e3);
      g.lambda2[i] = log_uniform(1e-4, 10.0);
      g.k_r[i] = log_uniform(1e-3, 1e4);
      g.phi[i] = log_uniform(1e-5, 1.0);
      g.rho[i] = log_uniform(1e-3, 1e5);
      g.epsilon[i] = log_uniform(1e-6, 0.1);
      g.sigma[i] = log_uniform(1e-3, 100.0);
      g.k_min[i] = log_uniform(1e-3, 50.0);
      g.k_max[i] = g.k_min[i] + log_uniform(1e-3, 100.0);
      g.m_bar[i] = log_uniform(1e-4, 1.0);
    }
    g.accel_filter_hz = uniform(0.0, 200.0);
    ASSERT_NO_THROW(g.validate());
    AbnftsmcState<kJoints> state;
    ControlInputN<kJoints> in = zero_sample<kJoints>(kJoints);
    for (int i = 0; i < kJoints; ++i) {
      in.qd[i] = uniform(-10.0, 10.0);
    }
    state.reset(g, in.qd);
    for (int i = 0; i < kJoints; ++i) {
      const double scale = std::pow(10.0, uniform(-12.0, 0.5));  // errors from 1e-12 to 3 rad
      in.q_d[i] = uniform(-3.0, 3.0);
      in.q[i] = in.q_d[i] + scale * uniform(-1.0, 1.0);
      in.qd_d[i] = uniform(-5.0, 5.0);
      in.qd[i] = in.qd_d[i] + std::pow(10.0, uniform(-12.0, 1.0)) * uniform(-1.0, 1.0);
      in.qdd_d[i] = uniform(-50.0, 50.0);
      in.previous_torque_nm[i] = uniform(-10.0, 10.0);
    }
    const double period = uniform(1e-4, 0.01);
    AbnftsmcOutput<kJoints> out;
    abnftsmc_step<kJoints>(g, period, lowpass_alpha(g.accel_filter_hz, period), in, state, out);
    for (int i = 0; i < kJoints; ++i) {
      ASSERT_TRUE(std::isfinite(out.torque_nm[i])) << "case " << c << " joint " << i;
      ASSERT_TRUE(std::isfinite(out.sliding[i]));
      // Bound from eq. (8) term by term.
      const double e = std::abs(in.q[i] - in.q_d[i]), ed = std::abs(in.qd[i] - in.qd_d[i]);
      const double s_bound =
          e + g.lambda1[i] * std::pow(e, g.gamma1[i]) + g.lambda2[i] * std::pow(ed, g.gamma2[i]);
      const double u_bound = std::abs(in.qdd_d[i]) +
                             (1.0 + g.gamma1[i] * g.lambda1[i] * std::pow(e, g.gamma1[i] - 1.0)) *
                                 std::pow(ed, 2.0 - g.gamma2[i]) / (g.gamma2[i] * g.lambda2[i]) +
                             g.k_r[i] * s_bound + g.k_max[i];
      const double bound = g.m_bar[i] * u_bound + std::abs(out.n_hat[i]);
      ASSERT_LE(std::abs(out.torque_nm[i]), bound * (1.0 + 1e-9) + 1e-12) << "case " << c;
      ASSERT_GE(out.k_hat[i], g.k_min[i]);
      ASSERT_LE(out.k_hat[i], g.k_max[i]);
      ++checked;
    }
  }
  EXPECT_GE(checked, kCases);
}

TEST(Abnftsmc, FixedAndDynamicSizesAgree) {
  const auto g3 = gains<3>(3);
  const auto gd = gains<Eigen::Dynamic>(3);
  AbnftsmcState<3> s3;
  AbnftsmcState<Eigen::Dynamic> sd;
  s3.reset(g3, Vec<3>::Zero());
  sd.reset(gd, Vec<Eigen::Dynamic>::Zero(3));
  std::mt19937_64 rng(3);
  for (int k = 0; k < 200; ++k) {
    ControlInputN<3> a = zero_sample<3>(3);
    for (int i = 0; i < 3; ++i) {
      a.q[i] = std::uniform_real_distribution<double>(-0.1, 0.1)(rng);
      a.qd[i] = std::uniform_real_distribution<double>(-1, 1)(rng);
      a.qdd_d[i] = std::uniform_real_distribution<double>(-3, 3)(rng);
    }
    ControlInput b;  // the dynamic-size form the Controller interface takes
    b.q_d = a.q_d;
    b.qd_d = a.qd_d;
    b.qdd_d = a.qdd_d;
    b.q = a.q;
    b.qd = a.qd;
    b.previous_torque_nm = a.previous_torque_nm;
    b.previous_saturated = a.previous_saturated;
    AbnftsmcOutput<3> o3;
    AbnftsmcOutput<Eigen::Dynamic> od;
    abnftsmc_step<3>(g3, 0.002, 0.3, a, s3, o3);
    abnftsmc_step<Eigen::Dynamic>(gd, 0.002, 0.3, b, sd, od);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(o3.torque_nm[i], od.torque_nm[i]);
      EXPECT_EQ(o3.k_hat[i], od.k_hat[i]);
    }
  }
}

// Anti-windup: with |s| far outside the dead zone K̂ grows by L ρ (|s| − ε) a period; while
// the last torque was not achieved (saturated) the growth is off and only the leakage acts.
TEST(Abnftsmc, TheAdaptiveGainDoesNotWindUpWhileTheTorqueIsSaturated) {
  auto g = gains<1>(1);
  g.k_min[0] = 20.0;
  g.k_max[0] = 400.0;
  AbnftsmcState<1> free_state, held_state;
  free_state.reset(g, Vec<1>::Zero());
  held_state.reset(g, Vec<1>::Zero());
  free_state.k_hat[0] = held_state.k_hat[0] = 30.0;
  ControlInputN<1> in = zero_sample<1>(1);
  in.q[0] = 0.2;  // e = 0.2 rad: s ≈ 0.2 + Λ1 0.2^γ1 ≫ ε
  AbnftsmcOutput<1> out;
  abnftsmc_step<1>(g, 0.002, 1.0, in, free_state, out);
  const double s = out.sliding[0];
  EXPECT_NEAR(free_state.k_hat[0],
              30.0 + 0.002 * (g.rho[0] * (std::abs(s) - g.epsilon[0]) - g.sigma[0] * 10.0), 1e-9);
  in.previous_saturated[0] = 1.0;
  abnftsmc_step<1>(g, 0.002, 1.0, in, held_state, out);
  EXPECT_NEAR(held_state.k_hat[0], 30.0 - 0.002 * g.sigma[0] * 10.0, 1e-12);  // leak only
  for (int k = 0; k < 1000; ++k) abnftsmc_step<1>(g, 0.002, 1.0, in, held_state, out);
  EXPECT_LT(held_state.k_hat[0], 30.0);  // 2 s saturated: K̂ leaked towards K_min
  EXPECT_GE(held_state.k_hat[0], g.k_min[0]);
}

TEST(Tde, ExactAfterOnePeriodWhenTheLumpedTermIsConstant) {
  // Plant M q̈ + N = τ with constant N, integrated exactly over each period (constant τ).
  const double m = 0.05, lumped = 0.37, period = 0.002;
  Vec<1> m_bar = Vec<1>::Constant(m);
  TdeState<1> tde;
  double v = 0.2;
  tde.reset(Vec<1>::Constant(v));
  double tau_prev = 0.9;
  v += period * (tau_prev - lumped) / m;  // the plant moved under τ(t − L)
  Vec<1> n_hat;
  tde_update<1>(m_bar, 1.0, period, 0.0, Vec<1>::Zero(), Vec<1>::Constant(v),
                Vec<1>::Constant(tau_prev), tde, n_hat);
  EXPECT_NEAR(n_hat[0], lumped, 1e-12);
  for (int k = 0; k < 20; ++k) {  // and stays exact whatever the torque does
    tau_prev = std::sin(0.3 * k);
    v += period * (tau_prev - lumped) / m;
    tde_update<1>(m_bar, 1.0, period, 0.0, Vec<1>::Zero(), Vec<1>::Constant(v),
                  Vec<1>::Constant(tau_prev), tde, n_hat);
    EXPECT_NEAR(n_hat[0], lumped, 1e-10);
  }
}

// The loop delay: the reading the estimator gets is `delay` periods old (v piecewise linear
// in time, each period's torque constant), so the acceleration it differences was produced by
// the torque 1 + delay periods back. Paired over the right delay — whole or fractional — the
// estimate is exact whatever the torque does; paired with the last period's torque (delay 0,
// the estimator before this fix) it is off by M̄ times the torque's change over the delay.
TEST(Tde, PairsEachAccelerationWithTheTorqueThatProducedItOverTheLoopDelay) {
  const double m = 0.05, lumped = 0.37, period = 0.002;
  const Vec<1> m_bar = Vec<1>::Constant(m);
  for (const double delay : {1.0, 2.0, 1.5, 2.25}) {
    std::vector<double> v{0.2}, tau;  // v[j]: velocity at t_j; tau[j]: torque over [t_j, t_j+1)
    auto velocity_at = [&](double t_periods) {  // linear between periods, v[0] before t_0
      if (t_periods <= 0.0) return v[0];
      const int j = static_cast<int>(t_periods);
      const double f = t_periods - j;
      return j + 1 < static_cast<int>(v.size()) ? (1.0 - f) * v[j] + f * v[j + 1] : v[j];
    };
    TdeState<1> aligned, unaligned, predicted;
    aligned.reset(Vec<1>::Constant(v[0]));
    unaligned.reset(Vec<1>::Constant(v[0]));
    predicted.reset(Vec<1>::Constant(v[0]));
    double worst_aligned = 0.0, worst_unaligned = 0.0, worst_predicted = 0.0;
    for (int k = 1; k < 60; ++k) {
      tau.push_back(std::sin(0.3 * k) + 0.2 * std::cos(1.1 * k));  // τ_{k−1}
      v.push_back(v.back() + period * (tau.back() - lumped) / m);  // v_k
      const Vec<1> reading = Vec<1>::Constant(velocity_at(k - delay));
      Vec<1> n_a, n_u, n_p;
      const Vec<1> torque = Vec<1>::Constant(tau.back());
      // M̄ = M here, so β = 1 − M̄/M = 0: the aligned pairing alone.
      tde_update<1>(m_bar, 1.0, period, delay, Vec<1>::Zero(), reading, torque, aligned, n_a);
      tde_update<1>(m_bar, 1.0, period, 0.0, Vec<1>::Zero(), reading, torque, unaligned, n_u);
      // β = 1 gives back the textbook pairing with the last torque, whatever the delay.
      tde_update<1>(m_bar, 1.0, period, delay, Vec<1>::Ones(), reading, torque, predicted, n_p);
      if (k > delay + 3) {  // once the history covers the delay
        worst_aligned = std::max(worst_aligned, std::abs(n_a[0] - lumped));
        worst_unaligned = std::max(worst_unaligned, std::abs(n_u[0] - lumped));
        worst_predicted = std::max(worst_predicted, std::abs(n_p[0] - n_u[0]));
      }
    }
    EXPECT_LT(worst_aligned, 1e-9) << "delay " << delay;
    EXPECT_GT(worst_unaligned, 0.1) << "delay " << delay;  // the defect this replaces
    EXPECT_LT(worst_predicted, 1e-12) << "delay " << delay;
  }
}

TEST(Abnftsmc, WithPerfectEstimationSDecreasesOutsideTheBoundaryLayerAndEntersIt) {
  // One joint, M q̈ + N = τ with constant N; M̄ = M, so the TDE is exact (test above) and
  // ṡ = γ2 Λ2 |ė|^(γ2−1) (−K_r s − K̂ sat(s/φ)). Small period so that the discrete loop
  // follows the continuous one.
  const double m = 0.05, lumped = -0.4, period = 1e-4;
  auto g = gains<1>(1);
  g.m_bar[0] = m;
  g.accel_filter_hz = 0.0;
  AbnftsmcState<1> state;
  state.reset(g, Vec<1>::Zero());
  double q = 0.5, v = 0.0, tau_prev = lumped;  // starts at rest, held
  double previous_s = 1e9;
  bool entered = false;
  for (int k = 0; k < 200000 && !entered; ++k) {
    ControlInputN<1> in = zero_sample<1>(1);
    in.q[0] = q;
    in.qd[0] = v;
    in.previous_torque_nm[0] = tau_prev;
    AbnftsmcOutput<1> out;
    abnftsmc_step<1>(g, period, 1.0, in, state, out);
    const double s = std::abs(out.sliding[0]);
    if (s > g.phi[0]) {
      ASSERT_LE(s, previous_s + 1e-12) << "step " << k;
    } else {
      entered = true;
    }
    previous_s = s;
    tau_prev = out.torque_nm[0];
    v += period * (tau_prev - lumped) / m;
    q += period * v;
  }
  EXPECT_TRUE(entered);
}

TEST(AbnftsmcGains, ConstraintsOfSpecSection4AreEnforced) {
  auto message = [](auto edit) -> std::string {
    auto g = gains<Eigen::Dynamic>(2);
    edit(g);
    try {
      g.validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  using G = AbnftsmcGains<Eigen::Dynamic>;
  EXPECT_EQ(message([](G&) {}), "");
  EXPECT_NE(message([](G& g) { g.gamma2[1] = 2.3; }).find("gamma2[1] = 2.3"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.gamma2[0] = 1.0; }).find("1 < gamma2 < 2"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.gamma1[0] = 1.4; }).find("gamma1 > gamma2"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.lambda1[0] = 0.0; }).find("lambda1[0]"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.phi[1] = -1.0; }).find("phi[1]"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.m_bar[0] = 0.0; }).find("m_bar[0]"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.k_max[0] = 1.0; }).find("k_max[0]"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.rho[0] = NAN; }).find("not finite"), std::string::npos);
  EXPECT_NE(message([](G& g) { g.sigma.resize(1); }).find("one per joint"), std::string::npos);
}

}  // namespace
}  // namespace smc::control
