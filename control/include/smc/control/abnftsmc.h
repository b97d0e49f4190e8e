// Adaptive backstepping nonsingular fast terminal sliding-mode control with time-delay
// estimation (ABNFTSMC-TDE), SPEC §4 eqs. (6)–(9). All operations are per joint;
// sig(x)^a := |x|^a sign(x).
//
//   e = q − q_d,  ė = q̇ − q̇_d
//   s = e + Λ1 sig(e)^γ1 + Λ2 sig(ė)^γ2                                            (6)
//   N̂ = τ(t − L) − M̄ q̈(t − L)   (q̈ paired with its torque over tde_delay_s: tde.h)  (7)
//   u = q̈_d − (γ2 Λ2)⁻¹ (1 + γ1 Λ1 |e|^(γ1−1)) sig(ė)^(2−γ2) − K_r s − K̂ sat(s/φ)
//   τ = M̄ u + N̂                                                                    (8)
//   dK̂/dt = ρ (|s| − ε)₊ − σ (K̂ − K_min),  K̂ ∈ [K_min, K_max]                      (9)
//   (the ρ term off while the last torque was not achieved: anti-windup, docs/control.md)
//
// Nonsingular: no term divides by e or ė (γ1 − 1 > 0, 2 − γ2 > 0). The step is a free
// function on a constant gains struct and a separate state (STYLE: model vs data), noexcept
// and allocation free, for N = 1..7 fixed or N = Eigen::Dynamic (≤ 12 joints, stack storage).
#pragma once

#include <cmath>

#include "smc/control/controller.h"
#include "smc/control/tde.h"

namespace smc::control {

// Gains of eqs. (6)–(9), one value per joint (n each). Units: e in rad, ė in rad/s, s in rad,
// u in rad/s².
template <int N>
struct AbnftsmcGains {
  Vec<N> lambda1;                // Λ1 [rad^(1−γ1)] > 0, fast-terminal term of the surface
  Vec<N> lambda2;                // Λ2 [rad^(1−γ2) s^γ2] > 0, derivative term of the surface
  Vec<N> gamma1;                 // γ1 > γ2
  Vec<N> gamma2;                 // 1 < γ2 < 2
  Vec<N> k_r;                    // K_r [1/s²] >= 0, linear reaching gain
  Vec<N> phi;                    // φ [rad] > 0, boundary-layer half-width
  Vec<N> rho;                    // ρ [1/s³] >= 0, adaptation rate
  Vec<N> epsilon;                // ε [rad] >= 0, adaptation dead zone
  Vec<N> sigma;                  // σ [1/s] >= 0, leakage
  Vec<N> k_min;                  // K_min [rad/s²] >= 0
  Vec<N> k_max;                  // K_max [rad/s²] >= K_min
  Vec<N> m_bar;                  // M̄ [kg·m²] > 0, constant diagonal inertia of the TDE
  double accel_filter_hz = 0.0;  // cutoff of the q̈ low-pass [Hz]; 0 = unfiltered
  double tde_delay_s = 0.0;      // loop delay the TDE pairs torques over (tde.h) [s]
  // Not a gain: the weight of the torque change over that delay (tde.h), 1 − M̄/M_ii of the
  // nominal model, set by the factory (n); zero (fixed size) or empty (dynamic, read as zero)
  // when not set.
  Vec<N> tde_prediction = zero_or_empty<N>();

  int dof() const { return static_cast<int>(lambda1.size()); }

  // Throws GainError naming the field, joint, value and the constraint of SPEC §4 (the
  // constraints of the abnftsmc gain table, control/src/controllers/abnftsmc.cpp).
  void validate() const;
};

// AbnftsmcGains<N>::validate() for every N (defined in control/src/controllers/abnftsmc.cpp).
void validate_abnftsmc_gains(const AbnftsmcGains<Eigen::Dynamic>& gains);

template <int N>
void AbnftsmcGains<N>::validate() const {
  if constexpr (N == Eigen::Dynamic) {
    validate_abnftsmc_gains(*this);
  } else {
    const AbnftsmcGains<Eigen::Dynamic> dynamic{.lambda1 = lambda1,
                                                .lambda2 = lambda2,
                                                .gamma1 = gamma1,
                                                .gamma2 = gamma2,
                                                .k_r = k_r,
                                                .phi = phi,
                                                .rho = rho,
                                                .epsilon = epsilon,
                                                .sigma = sigma,
                                                .k_min = k_min,
                                                .k_max = k_max,
                                                .m_bar = m_bar,
                                                .accel_filter_hz = accel_filter_hz,
                                                .tde_delay_s = tde_delay_s,
                                                .tde_prediction = tde_prediction};
    validate_abnftsmc_gains(dynamic);
  }
}

// The controller's memory between control periods.
template <int N>
struct AbnftsmcState {
  Vec<N> k_hat;  // K̂ [rad/s²] (n), adaptive switching gain
  TdeState<N> tde;

  void reset(const AbnftsmcGains<N>& gains, const Vec<N>& velocity) {
    k_hat = gains.k_min;
    tde.reset(velocity);
  }
};

// What one step returns (n each).
template <int N>
struct AbnftsmcOutput {
  Vec<N> torque_nm;  // τ of eq. (8) [N·m]
  Vec<N> sliding;    // s of eq. (6) [rad]
  Vec<N> k_hat;      // K̂ after the update of eq. (9) [rad/s²]
  Vec<N> n_hat;      // N̂ of eq. (7) [N·m]
};

// sat(x) = clamp(x, −1, 1).
inline double sat(double x) {
  return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x);
}

// One control period of eqs. (6)–(9). Noexcept, allocation free.
template <int N>
void abnftsmc_step(const AbnftsmcGains<N>& g, double period_s, double filter_alpha,
                   const ControlInputN<N>& in, AbnftsmcState<N>& state,
                   AbnftsmcOutput<N>& out) noexcept {
  const Vec<N> prediction =
      g.tde_prediction.size() == in.q.size() ? g.tde_prediction : Vec<N>::Zero(in.q.size());
  tde_update<N>(g.m_bar, filter_alpha, period_s, g.tde_delay_s / period_s, prediction, in.qd,
                in.previous_torque_nm, state.tde, out.n_hat);
  const int n = static_cast<int>(in.q.size());
  out.torque_nm.resize(n);
  out.sliding.resize(n);
  for (int i = 0; i < n; ++i) {
    const double e = in.q[i] - in.q_d[i];
    const double ed = in.qd[i] - in.qd_d[i];
    const double abs_e = std::abs(e), abs_ed = std::abs(ed);
    // |e|^(γ1−1) and |ė|^γ2, one pow each; the other powers follow from them.
    const double e_pow = abs_e > 0.0 ? std::pow(abs_e, g.gamma1[i] - 1.0) : 0.0;  // |e|^(γ1−1)
    const double ed_pow = abs_ed > 0.0 ? std::pow(abs_ed, g.gamma2[i]) : 0.0;     // |ė|^γ2
    const double sign_e = e > 0.0 ? 1.0 : (e < 0.0 ? -1.0 : 0.0);
    const double sign_ed = ed > 0.0 ? 1.0 : (ed < 0.0 ? -1.0 : 0.0);
    const double s = e + g.lambda1[i] * sign_e * abs_e * e_pow + g.lambda2[i] * sign_ed * ed_pow;
    // sig(ė)^(2−γ2) = sign(ė) |ė|² / |ė|^γ2 (zero at ė = 0).
    const double ed_term = ed_pow > 0.0 ? sign_ed * abs_ed * abs_ed / ed_pow : 0.0;
    const double u =
        in.qdd_d[i] -
        (1.0 + g.gamma1[i] * g.lambda1[i] * e_pow) * ed_term / (g.gamma2[i] * g.lambda2[i]) -
        g.k_r[i] * s - state.k_hat[i] * sat(s / g.phi[i]);
    out.torque_nm[i] = g.m_bar[i] * u + out.n_hat[i];
    out.sliding[i] = s;
    // Eq. (9), forward Euler at the control period, then the clamp. Anti-windup: while the
    // last torque was not achieved (converter or joint-limit clamp), |s| cannot be brought
    // down by a larger K̂, so the growth term is off and only the leakage acts.
    const double excess = std::abs(s) - g.epsilon[i];
    const bool saturated =
        in.previous_saturated.size() == in.q.size() && in.previous_saturated[i] > 0.5;
    const double growth = saturated ? 0.0 : g.rho[i] * (excess > 0.0 ? excess : 0.0);
    double k = state.k_hat[i] + period_s * (growth - g.sigma[i] * (state.k_hat[i] - g.k_min[i]));
    k = k < g.k_min[i] ? g.k_min[i] : (k > g.k_max[i] ? g.k_max[i] : k);
    state.k_hat[i] = k;
  }
  out.k_hat = state.k_hat;
}

}  // namespace smc::control
