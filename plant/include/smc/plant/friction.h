// Joint friction of SPEC §2: Coulomb + Stribeck + viscous, with a static band at rest.
#pragma once

#include <cmath>

namespace smc::plant {

// Friction of one joint, joint side. Invariant (checked by validate_friction):
// 0 <= coulomb_nm <= static_nm, stribeck_velocity_rad_s > 0, viscous_nm_s_per_rad >= 0.
template <typename T = double>
struct FrictionParams {
  T coulomb_nm{0.0};               // τ_c [N·m], dry friction while sliding fast
  T static_nm{0.0};                // τ_s [N·m], breakaway torque at rest (Stribeck peak)
  T stribeck_velocity_rad_s{0.1};  // v_s [rad/s], width of the Stribeck dip
  T viscous_nm_s_per_rad{0.0};     // b [N·m·s/rad]
};

// Magnitude of the dry (Coulomb + Stribeck) friction at joint velocity v [rad/s]:
// τ_c + (τ_s − τ_c) exp(−(v/v_s)²)  [N·m].
template <typename T>
T dry_friction_nm(const FrictionParams<T>& f, const T& velocity_rad_s) {
  using std::exp;
  const T x = velocity_rad_s / f.stribeck_velocity_rad_s;
  return f.coulomb_nm + (f.static_nm - f.coulomb_nm) * exp(-x * x);
}

// Friction torque of a sliding joint (v ≠ 0), SPEC §2: dry(v) sign(v) + b v  [N·m].
// It opposes motion, so it is subtracted from the motor torque in eq. (1).
template <typename T>
T sliding_friction_nm(const FrictionParams<T>& f, const T& velocity_rad_s) {
  const T dry = dry_friction_nm(f, velocity_rad_s);
  const T signed_dry = velocity_rad_s > T(0.0) ? dry : (velocity_rad_s < T(0.0) ? -dry : T(0.0));
  return signed_dry + f.viscous_nm_s_per_rad * velocity_rad_s;
}

// Implicit dry friction over one time step (the static band of SPEC §2). Given the velocity
// v_free [rad/s] the joint would reach at the end of the step without dry friction, the
// joint's inverse effective inertia [1/(kg·m²)] and the largest impulse dry friction can
// deliver in the step (dry(v)·dt) [N·m·s], returns the friction impulse [N·m·s]: exactly the
// impulse that stops the joint when it is small enough (stiction: a joint at rest whose net
// torque is below τ_s stays at rest, no creep), otherwise the full impulse against the motion.
template <typename T>
T dry_friction_impulse(const T& v_free, const T& inverse_inertia, const T& max_impulse) {
  const T stop = -v_free / inverse_inertia;
  if (stop > max_impulse) return max_impulse;
  if (stop < -max_impulse) return -max_impulse;
  return stop;
}

}  // namespace smc::plant
