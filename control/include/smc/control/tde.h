// Time-delay estimation, SPEC §4 eq. (7): the lumped unknown dynamics N of
//   M̄ q̈ + N = τ,   N = (M_h − M̄) q̈ + C_h q̇ + G_h + τ_f,
// estimated from one control period ago:  N̂(t) = τ(t − L) − M̄ q̈(t − L).
// q̈ comes from backward differences of the measured velocity, optionally low-pass filtered
// (first order, cutoff `accel_filter_hz`; the filter is a tunable part of the controller).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>

#include "smc/control/joint_vector.h"

namespace smc::control {

// The estimator's memory between control periods.
template <int N>
struct TdeState {
  Vec<N> previous_velocity_rad_s;  // q̇ at the previous period (n)
  Vec<N> acceleration_rad_s2;      // filtered q̈ estimate (n)
  bool primed = false;             // false until a first velocity has been seen

  void reset(const Vec<N>& velocity) {
    previous_velocity_rad_s = velocity;
    acceleration_rad_s2.setZero(velocity.size());
    primed = true;
  }
};

// Smoothing factor of the first-order low-pass at period L: α = 1 − exp(−2π f_c L); 1 when
// the filter is off (f_c <= 0).
inline double lowpass_alpha(double cutoff_hz, double period_s) {
  if (cutoff_hz <= 0.0) return 1.0;
  return 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * period_s);
}

// Updates the q̈ estimate with the velocity measured now and returns N̂ (n) [N·m] from the
// torque applied during the last period. Noexcept, no allocation.
template <int N>
void tde_update(const Vec<N>& m_bar, double alpha, double period_s, const Vec<N>& velocity,
                const Vec<N>& previous_torque_nm, TdeState<N>& state, Vec<N>& n_hat) noexcept {
  if (!state.primed) state.reset(velocity);
  const Vec<N> raw = (velocity - state.previous_velocity_rad_s) / period_s;
  state.acceleration_rad_s2 += alpha * (raw - state.acceleration_rad_s2);
  state.previous_velocity_rad_s = velocity;
  n_hat = previous_torque_nm - m_bar.cwiseProduct(state.acceleration_rad_s2);
}

}  // namespace smc::control
