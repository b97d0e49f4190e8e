// Internal: what the host reads a read delay late, from a rollout's positions at every
// firmware tick (shared by the one-joint and the whole-arm rollouts).
#pragma once

#include <cmath>
#include <cstddef>
#include <type_traits>

namespace smc::identify::detail {

// out[k] = the position at t_k − delay, linear between ticks: `ticks` holds the position at
// every firmware tick (ticks[0] at t_0, `sub` ticks per sample), `delay_ticks` = delay / tick.
// Before the first tick, the first position. Differentiable in the delay for a Jet.
template <typename T>
void read_delayed(const T* ticks, int samples, int sub, const T& delay_ticks, T* out) {
  double whole;
  if constexpr (std::is_floating_point_v<T>) {
    whole = std::floor(delay_ticks);
  } else {
    whole = std::floor(delay_ticks.a);
  }
  const T frac = delay_ticks - T(whole);
  const long shift = static_cast<long>(whole);
  for (int k = 0; k < samples; ++k) {
    const long i = static_cast<long>(k) * sub - shift;  // tick index at t_k − whole·dt
    // Between tick i − 1 and tick i: weight frac toward the older one.
    out[k] = i <= 0 ? ticks[0]
                    : ticks[static_cast<size_t>(i)] * (T(1.0) - frac) +
                          ticks[static_cast<size_t>(i - 1)] * frac;
  }
}

}  // namespace smc::identify::detail
