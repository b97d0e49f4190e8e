// Time-delay estimation, SPEC §4 eq. (7): the lumped unknown dynamics N of
//   M̄ q̈ + N = τ,   N = (M_h − M̄) q̈ + C_h q̇ + G_h + τ_f,
// estimated from one control period ago:  N̂(t) = τ(t − L) − M̄ q̈(t − L), with each q̈ paired
// with the torque that produced it over the loop's delay, and the share of the torque change
// since then that belongs to N added (tde_update). q̈ comes from backward differences of the
// measured velocity, optionally low-pass filtered (first order, cutoff `accel_filter_hz`; the
// filter is a tunable part of the controller).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <numbers>

#include "smc/control/joint_vector.h"

namespace smc::control {

// How many past torques the estimator keeps: the longest delay it can pair is
// kTdeHistory − 2 control periods.
inline constexpr int kTdeHistory = 32;

// The estimator's memory between control periods.
template <int N>
struct TdeState {
  Vec<N> previous_velocity_rad_s;                  // q̇ at the previous period (n)
  Vec<N> acceleration_rad_s2;                      // filtered q̈ estimate (n)
  std::array<Vec<N>, kTdeHistory> torque_history;  // τ achieved, newest at `head` [N·m]
  int head = 0;
  bool primed = false;  // false until a first velocity has been seen

  void reset(const Vec<N>& velocity) {
    previous_velocity_rad_s = velocity;
    acceleration_rad_s2.setZero(velocity.size());
    for (Vec<N>& t : torque_history) t.setZero(velocity.size());
    head = 0;
    primed = true;
  }
};

// Smoothing factor of the first-order low-pass at period L: α = 1 − exp(−2π f_c L); 1 when
// the filter is off (f_c <= 0).
inline double lowpass_alpha(double cutoff_hz, double period_s) {
  if (cutoff_hz <= 0.0) return 1.0;
  return 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * period_s);
}

// Updates the q̈ estimate with the velocity measured now and returns N̂ (n) [N·m].
//
// Alignment: a velocity read now is `delay` old (the bus latency and the goal's wait for the
// firmware tick: the gain table's tde_delay_s), so the backward difference of two readings is
// the mean q̈ over the period that ended `delay` ago, and the torque that produced it is the
// one achieved `delay_periods` = delay / L before the last period's, τ_a (from the history,
// interpolated linearly between periods). Paired so, τ_a − M̄ q̈ is the lumped term as it was
// then. The lumped term has moved since: the plant turned the torque change τ(t − L) − τ_a into
// M q̈ + ΔN, of which (M − M̄) q̈ belongs to N, so the estimate adds that share,
//   N̂ = τ_a − M̄ q̈ + β (τ(t − L) − τ_a),   β = 1 − M̄/M_ii  (`prediction`, in [0, 1]),
// with M_ii the nominal model's. For M̄ ≪ M_ii (β → 1) this is the textbook pairing with the
// last period's torque, N̂ = τ(t − L) − M̄ q̈, which predicts well; for M̄ → M_ii (β → 0) it is
// the aligned pairing, which the textbook form turns into chattering (docs/control.md, "TDE
// alignment"). q̈ may be low-passed (alpha); the torques are not, and the filter's own lag,
// about (1 − α)/α periods (1.5 at 40 Hz and 2 ms), is not compensated: filtering the paired
// torque the same way (a variant measured once, not kept) lost 4–9× at the default M̄.
// `previous_torque_nm` is τ of the last period (pushed into the history here). Noexcept, no
// allocation.
template <int N>
void tde_update(const Vec<N>& m_bar, double alpha, double period_s, double delay_periods,
                const Vec<N>& prediction, const Vec<N>& velocity, const Vec<N>& previous_torque_nm,
                TdeState<N>& state, Vec<N>& n_hat) noexcept {
  if (!state.primed) state.reset(velocity);
  const Vec<N> raw = (velocity - state.previous_velocity_rad_s) / period_s;
  state.acceleration_rad_s2 += alpha * (raw - state.acceleration_rad_s2);
  state.previous_velocity_rad_s = velocity;
  state.head = (state.head + 1) % kTdeHistory;
  state.torque_history[static_cast<size_t>(state.head)] = previous_torque_nm;
  double d = delay_periods > 0.0 ? delay_periods : 0.0;
  if (d > kTdeHistory - 2) d = kTdeHistory - 2;
  const int i0 = static_cast<int>(d);
  const double f = d - i0;
  auto past = [&](int i) -> const Vec<N>& {
    return state.torque_history[static_cast<size_t>((state.head - i + kTdeHistory) % kTdeHistory)];
  };
  const Vec<N> aligned = (1.0 - f) * past(i0) + f * past(i0 + 1);
  n_hat = aligned - m_bar.cwiseProduct(state.acceleration_rad_s2) +
          prediction.cwiseProduct(previous_torque_nm - aligned);
}

}  // namespace smc::control
