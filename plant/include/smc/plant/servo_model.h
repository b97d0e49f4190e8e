// The servo firmware model of SPEC §2.1: a position-mode Dynamixel X-series servo.
//
// Per firmware tick the servo compares goal and present position in encoder ticks, computes a
// duty cycle from its P/I/D gains with the manual's scaling, clamps it to the PWM limit, and
// applies V = duty·V_in to a DC motor with back-EMF (eq. 3). The motor torque, friction and
// armature are joint side (after the gearbox).
#pragma once

#include <cmath>
#include <numbers>
#include <string>
#include <type_traits>

#include "smc/plant/friction.h"

namespace smc::plant {

inline constexpr double kPwmFullScaleRaw = 885.0;  // PWM register value of duty 1.0
inline constexpr int kDefaultTicksPerTurn = 4096;  // X-series encoder: ticks per revolution
inline constexpr double kDefaultVelocityUnitRadS = 0.229 * 2.0 * std::numbers::pi / 60.0;

// Electro-mechanical parameters of one servo, joint side; templated so that identification
// can differentiate through them with ceres::Jet.
template <typename T = double>
struct MotorParams {
  T torque_constant_nm_per_a{1.0};  // k_t [N·m/A] = [V·s/rad], joint side (gearbox included)
  T resistance_ohm{5.0};            // R [Ω], winding resistance
  T armature_kg_m2{0.0};            // J_a [kg·m²], rotor inertia reflected to the joint
  FrictionParams<T> friction;       // gearbox friction
};

// The firmware's position loop (control table items and the scaling that turns them into a
// duty cycle: duty = (kp e / p_div + ki Σe / i_div + kd Δe / d_div) / 885).
struct FirmwareParams {
  int p_gain_raw = 800;        // Position P Gain (address 84)
  int i_gain_raw = 0;          // Position I Gain (address 82); Σe summed once per tick
  int d_gain_raw = 0;          // Position D Gain (address 80); Δe = change of e over one tick
  double p_divisor = 128.0;    // D_kp: 128 in the X-series manual, 256 observed on the XL330
  double i_divisor = 65536.0;  // manual scaling of the I gain
  double d_divisor = 16.0;     // manual scaling of the D gain
  int pwm_limit_raw = 885;     // PWM Limit (address 36); duty_max = pwm_limit / 885
  double rate_hz = 1000.0;     // firmware position-loop rate [Hz]

  double duty_max() const { return pwm_limit_raw / kPwmFullScaleRaw; }
};

// One servo: motor, firmware, supply and the sensor resolution the host sees.
struct ServoModel {
  std::string model_name = "generic";  // e.g. "XL330-M288", "XM430-W350"
  MotorParams<double> motor;
  FirmwareParams firmware;
  double supply_voltage_v = 12.0;                         // V_in [V]
  int ticks_per_turn = kDefaultTicksPerTurn;              // encoder ticks per revolution
  double velocity_unit_rad_s = kDefaultVelocityUnitRadS;  // Present Velocity LSB [rad/s]

  double rad_per_tick() const { return 2.0 * std::numbers::pi / ticks_per_turn; }
  double ticks_per_rad() const { return ticks_per_turn / (2.0 * std::numbers::pi); }
};

// SPEC eq. (4): stiffness of the unsaturated P loop, K_s = k_t V_in kp (ticks/rad) /
// (R D_kp 885)  [N·m/rad].
inline double stiffness_nm_per_rad(const ServoModel& s) {
  const double ticks_per_rad = s.ticks_per_rad();
  return s.motor.torque_constant_nm_per_a * s.supply_voltage_v * s.firmware.p_gain_raw *
         ticks_per_rad / (s.motor.resistance_ohm * s.firmware.p_divisor * kPwmFullScaleRaw);
}

// SPEC eq. (4): back-EMF damping B_e = k_t² / R  [N·m·s/rad].
inline double back_emf_damping_nm_s_per_rad(const ServoModel& s) {
  return s.motor.torque_constant_nm_per_a * s.motor.torque_constant_nm_per_a /
         s.motor.resistance_ohm;
}

// Rounds to whole ticks. For a floating-point T this is std::round; for an automatic
// differentiation type (ceres::Jet) the value is rounded and the derivative passed through
// unchanged, so quantisation does not zero the gradient.
template <typename T>
T round_ticks(const T& x) {
  if constexpr (std::is_floating_point_v<T>) {
    return std::round(x);
  } else {
    return x + (std::round(x.a) - x.a);
  }
}

// SPEC eq. (3): joint torque [N·m] of the motor at duty cycle `duty` [-1, 1], supply voltage
// [V] and joint velocity [rad/s]: τ_m = k_t (duty·V_in − k_t q̇) / R.
template <typename T>
T motor_torque_nm(const MotorParams<T>& m, const T& duty, const T& supply_voltage_v,
                  const T& velocity_rad_s) {
  return m.torque_constant_nm_per_a *
         (duty * supply_voltage_v - m.torque_constant_nm_per_a * velocity_rad_s) / m.resistance_ohm;
}

// What the firmware keeps between ticks.
template <typename T = double>
struct FirmwareState {
  T error_sum_ticks{0.0};       // Σ e over ticks (for the I term)
  T previous_error_ticks{0.0};  // e at the previous tick (for the D term)
  bool has_previous = false;    // false until the first tick after torque on
};

// One firmware tick: goal and present position [rad] in, duty cycle out (clamped to
// ±duty_max). With `quantize` the error is taken in whole ticks as the firmware does
// (e_ticks = round((q_cmd − q)·ticks/2π), SPEC §2.1).
template <typename T>
T firmware_duty(const ServoModel& s, FirmwareState<T>& state, const T& goal_rad,
                const T& present_rad, bool quantize) {
  const double ticks_per_rad = s.ticks_per_rad();
  T e = (goal_rad - present_rad) * ticks_per_rad;
  if (quantize) e = round_ticks(e);
  const FirmwareParams& f = s.firmware;
  T u = T(f.p_gain_raw / f.p_divisor) * e;
  if (f.i_gain_raw != 0) {
    state.error_sum_ticks += e;
    u += T(f.i_gain_raw / f.i_divisor) * state.error_sum_ticks;
  }
  if (f.d_gain_raw != 0 && state.has_previous) {
    u += T(f.d_gain_raw / f.d_divisor) * (e - state.previous_error_ticks);
  }
  state.previous_error_ticks = e;
  state.has_previous = true;
  T duty = u / T(kPwmFullScaleRaw);
  const T limit = T(f.duty_max());
  if (duty > limit) duty = limit;
  if (duty < -limit) duty = -limit;
  return duty;
}

// Unsaturated half-width of the position error band [rad]: beyond it the duty is clamped
// (SPEC §3: duty_max · D_kp · 885 / kp ticks).
inline double unsaturated_band_rad(const ServoModel& s) {
  if (s.firmware.p_gain_raw <= 0) return 0.0;
  return s.firmware.duty_max() * s.firmware.p_divisor * kPwmFullScaleRaw / s.firmware.p_gain_raw *
         s.rad_per_tick();
}

}  // namespace smc::plant
