// Internal: the free rollouts of the servo models on one log (SPEC eq. 3 and 5), templated on
// the scalar so that Ceres differentiates them through the whole log, and the scores of a
// rollout against the measurement.
#pragma once

#include <ceres/jet.h>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "parameter_table.h"
#include "read_delay.h"
#include "smc/identify/servo_fit.h"
#include "smc/plant/dynamics.h"
#include "smc/plant/friction.h"
#include "smc/plant/servo_model.h"

namespace smc::identify::detail {

inline plant::ServoModel firmware_model(const FitLog& log, const ServoFitOptions& o) {
  plant::ServoModel s;
  s.firmware.p_gain_raw = static_cast<int>(std::lround(log.kp));
  s.firmware.p_divisor = o.p_divisor;
  s.firmware.pwm_limit_raw = static_cast<int>(std::lround(o.pwm_limit_raw));
  s.ticks_per_turn = o.ticks_per_turn;
  return s;
}

inline int substeps(const FitLog& log, const ServoFitOptions& o) {
  return std::max(1, static_cast<int>(std::lround(log.period_s / o.firmware_period_s)));
}

// Gravity torque on the identified joint of an arm load, as a function of that joint's angle
// (the others fixed at `q`). For a Jet the derivative is carried by the chain rule with
// dG_j/dq_j from central differences in double: the same first-order result as
// differentiating the RNEA with Jets, at a fraction of the cost.
template <typename T>
T arm_gravity(const ArmLoad& a, plant::JointVectord& q, const T& qj) {
  if constexpr (std::is_floating_point_v<T>) {
    q[a.joint] = qj;
    return plant::gravity_torque<double>(*a.arm, q)[a.joint];
  } else {
    const double h = 1e-6;
    q[a.joint] = qj.a;
    T out(plant::gravity_torque<double>(*a.arm, q)[a.joint]);
    q[a.joint] = qj.a + h;
    const double up = plant::gravity_torque<double>(*a.arm, q)[a.joint];
    q[a.joint] = qj.a - h;
    const double down = plant::gravity_torque<double>(*a.arm, q)[a.joint];
    out.v = ((up - down) / (2 * h)) * qj.v;
    return out;
  }
}

// Free rollout of the physical model (SPEC eq. 3 with the pendulum load) on one log.
template <typename T>
void rollout_physical(const T* p, const T& q0, const FitLog& log, const ServoFitOptions& o,
                      T* q_out) {
  const plant::ServoModel servo = firmware_model(log, o);
  const int sub = substeps(log, o);
  const T dt = T(log.period_s / sub);
  plant::MotorParams<T> motor;
  motor.torque_constant_nm_per_a = p[kBeta] / p[kAlpha];
  motor.resistance_ohm = p[kBeta] / (p[kAlpha] * p[kAlpha]);
  const plant::FrictionParams<T> friction{p[kCoulomb], p[kCoulomb] + p[kStaticExcess],
                                          p[kStribeckV], p[kViscous]};
  const double ml = log.load_mass_kg * log.load_length_m;
  const T inertia = T(ml * log.load_length_m + log.load_inertia_kg_m2) + p[kArmature];
  const T inverse_inertia = T(1.0) / inertia;
  plant::FirmwareState<T> fw;
  T q = q0;
  T v = T(log.velocity0_rad_s);
  const size_t n = log.position_rad.size();
  const double tick = servo.rad_per_tick();
  std::vector<double> goal_ticks(n);
  for (size_t k = 0; k < n; ++k) {
    goal_ticks[k] = o.quantize ? std::round(log.goal_rad[k] / tick) * tick : log.goal_rad[k];
  }
  // Position at every firmware tick; the host reads it `read delay` late (bus latency), so
  // the output at sample k is interpolated at t_k − δ.
  std::vector<T> ticks;
  ticks.reserve(n * static_cast<size_t>(sub) + 1);
  ticks.push_back(q);
  const ArmLoad* arm = log.arm_load ? &*log.arm_load : nullptr;
  plant::JointVectord q_arm;
  T arm_inverse_inertia = inverse_inertia;
  for (size_t k = 0; k + 1 < n; ++k) {
    const bool on = log.torque_on[k] > 0.5;
    if (!on) fw = plant::FirmwareState<T>{};
    if (arm) {
      // Inertia about the joint at this sample's posture (the other joints as logged).
      const std::vector<double>& qk = arm->positions[k];
      plant::JointVectord qd(static_cast<int>(qk.size()));
      for (size_t i = 0; i < qk.size(); ++i) qd[static_cast<int>(i)] = qk[i];
      const double m_jj = plant::mass_matrix<double>(*arm->arm, qd)(arm->joint, arm->joint);
      arm_inverse_inertia = T(1.0) / (T(m_jj) + p[kArmature]);
      q_arm = qd;
    }
    const T inv_j = arm ? arm_inverse_inertia : inverse_inertia;
    for (int s = 0; s < sub; ++s) {
      T tau = T(0.0), motor_abs = T(0.0), tau_motor = T(0.0);
      if (on) {
        // Whole ticks for the goal register and the encoder, as the firmware compares them.
        const T present = o.quantize ? plant::round_ticks<T>(q / T(tick)) * T(tick) : q;
        const T duty = plant::firmware_duty<T>(servo, fw, T(goal_ticks[k]), present, o.quantize);
        tau = plant::motor_torque_nm<T>(motor, duty, T(log.supply_v[k]), v);
        tau_motor = tau;
        motor_abs = tau < T(0.0) ? -tau : tau;
      }
      using std::sin;
      if (arm) {
        tau -= arm_gravity<T>(*arm, q_arm, q - p[kOffset]);
      } else {
        tau -= T(ml * o.gravity_m_s2) * sin(q - p[kOffset]);
      }
      tau -= friction.viscous_nm_s_per_rad * v;
      const T v_free = v + dt * tau * inv_j;
      // Load-dependent variants: the gearbox's dry friction grows with the torque it
      // transmits (ratio μ, another ratio when the load back-drives the motor, τ_m v < 0), with
      // a static excess of the same Stribeck shape as the joint's own.
      T mu = (o.model == ServoModelKind::kLoadAsymmetric && tau_motor * v < T(0.0))
                 ? p[kBackDrivenLoadFriction]
                 : p[kLoadFriction];
      if (o.model == ServoModelKind::kLoadStiction) {  // the other models hold it at 0
        using std::exp;
        const T x = v / p[kStribeckV];
        mu += p[kLoadStaticExcess] * exp(-x * x);
      }
      const T dry = plant::dry_friction_nm<T>(friction, v) + mu * motor_abs;
      const T impulse = plant::dry_friction_impulse<T>(v_free, inv_j, dry * dt);
      v = v_free + impulse * inv_j;
      q = q + dt * v;
      ticks.push_back(q);
    }
  }
  read_delayed<T>(ticks.data(), static_cast<int>(n), sub, p[kReadDelay] / dt, q_out);
}

// Free rollout of the delayed second-order transfer function; state reset to the measurement
// at the start of every torque-on segment. q_out is the measurement where torque is off.
template <typename T>
void rollout_tf(const T* p, const T& q0, const FitLog& log, const ServoFitOptions& o, T* q_out) {
  const int sub = substeps(log, o);
  const double h = log.period_s / sub;
  const size_t n = log.position_rad.size();
  // Goal at time t (linear interpolation between samples, so the delay is differentiable).
  auto goal_at = [&](const T& t) -> T {
    const T x = t / T(log.period_s);
    double xa;
    if constexpr (std::is_floating_point_v<T>) {
      xa = x;
    } else {
      xa = x.a;
    }
    if (xa <= 0.0) return T(log.goal_rad[0]);
    const size_t i = static_cast<size_t>(std::floor(xa));
    if (i + 1 >= n) return T(log.goal_rad[n - 1]);
    const T frac = x - T(static_cast<double>(i));
    return T(log.goal_rad[i]) + frac * T(log.goal_rad[i + 1] - log.goal_rad[i]);
  };
  T x = q0, xd = T(0.0);
  bool was_on = false;
  const T w2 = p[kOmega] * p[kOmega];
  const T damping = T(2.0) * p[kZeta] * p[kOmega];
  for (size_t k = 0; k < n; ++k) {
    const bool on = log.torque_on[k] > 0.5;
    if (on && !was_on && k > 0) {
      x = T(log.position_rad[k]);
      xd = k + 1 < n ? T((log.position_rad[k + 1] - log.position_rad[k]) / log.period_s) : T(0.0);
    }
    was_on = on;
    q_out[k] = on ? x : T(log.position_rad[k]);
    if (k + 1 == n) break;
    for (int s = 0; s < sub; ++s) {
      const T t = T(static_cast<double>(k) * log.period_s + s * h) - p[kDelay];
      const T u = goal_at(t);
      const T acc = w2 * (p[kGain] * u + p[kBias] - x) - damping * xd;
      xd = xd + T(h) * acc;  // semi-implicit Euler at the firmware period
      x = x + T(h) * xd;
    }
  }
}

template <int kParams>
struct RolloutCost {
  const FitLog* log;
  const ServoFitOptions* options;
  template <typename T>
  bool operator()(const T* p, const T* q0, T* residuals) const {
    const size_t n = log->position_rad.size();
    std::vector<T> q(n);
    if constexpr (kParams == kPhysical) {
      rollout_physical<T>(p, q0[0], *log, *options, q.data());
    } else {
      rollout_tf<T>(p, q0[0], *log, *options, q.data());
    }
    for (size_t k = 0; k < n; ++k) residuals[k] = q[k] - T(log->position_rad[k]);
    return true;
  }
};

// Free rollout with fitted-space parameters `p` (double): the simulated position per sample.
std::vector<double> rollout(const std::vector<double>& p, ServoModelKind kind, const FitLog& log,
                            const ServoFitOptions& o);

// MAE, RMS and residual whiteness of a free rollout (the transfer function: torque-on samples).
LogScore score(const std::vector<double>& p, ServoModelKind kind, const FitLog& log,
               const ServoFitOptions& o);

}  // namespace smc::identify::detail
