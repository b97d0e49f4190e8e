// Internal: the free rollout of a whole arm on one multi-joint log (issue 16): every joint's
// servo firmware model at the firmware rate, goal registers and encoders in whole ticks, the
// rigid-body dynamics of the arm with its payload (plant::InertialParams), and the host's read
// delay. Templated on the scalar, so that Ceres differentiates the joint positions by every
// servo's parameters, the payload's and the log's initial state at once.
//
// It is the plant's model (the same firmware, motor, dynamics and coupled dry-friction impulse,
// plant::dry_friction_velocity), integrated by semi-implicit Euler at the firmware tick (the
// plant: Heun by default) with the exact mass matrix at every step (the composite-rigid-body
// pass; the plant's inverse mass matrix for the friction is refreshed every 0.01 rad).
// ArmRollout.ReproducesThePlantWithTheTrueParameters measures what that costs; with the
// plant's Euler integrator and without friction it is exact. bench/identify_bench times it.
#pragma once

#include <cmath>
#include <type_traits>
#include <vector>

#include "read_delay.h"
#include "smc/plant/arm_model.h"
#include "smc/plant/dry_friction.h"
#include "smc/plant/dynamics.h"
#include "smc/plant/friction.h"
#include "smc/plant/servo_model.h"

namespace smc::identify::detail {

// One joint's servo as the whole-arm fit parametrises it: α = k_t/R [N·m/V] (torque per volt
// of duty), β = k_t²/R [N·m·s/rad] (back-EMF damping), the armature [kg·m²], Coulomb and
// static excess [N·m], Stribeck velocity [rad/s] and viscous friction [N·m·s/rad].
enum ArmServoIndex {
  kArmAlpha,
  kArmBeta,
  kArmArmature,
  kArmCoulomb,
  kArmStaticExcess,
  kArmStribeckV,
  kArmViscous
};
constexpr int kArmServoParams = 7;
// The payload: mass [kg] and centre of mass [m] in its link's frame (its inertia about the
// centre of mass is held at the robot file's).
enum ArmPayloadIndex { kPayloadMass, kPayloadComX, kPayloadComY, kPayloadComZ };
constexpr int kArmPayloadParams = 4;

// A multi-joint log as the rollout reads it: samples every period_s, every joint's goal,
// measured position, supply and torque-enable, joint-major (joint j, sample k at j·n + k).
struct ArmFitLog {
  std::string name;
  double period_s = 0.005;
  int samples = 0;
  std::vector<double> goal_rad, position_rad, supply_v, torque_on;  // (joints × samples)
  std::vector<double> velocity0_rad_s;                              // initial velocities (n)
  std::vector<double> kp;  // every joint's firmware Position P Gain in this log (n)

  double goal(int j, int k) const { return goal_rad[static_cast<size_t>(j * samples + k)]; }
  double position(int j, int k) const { return position_rad[static_cast<size_t>(j * samples + k)]; }
};

// What does not change during a fit: the robot (its links, its servos' firmware and
// encoders), the payload's link and inertia, the firmware period and whether ticks are whole.
struct ArmRolloutSetup {
  std::vector<plant::ServoModel> servos;  // every joint's (firmware, encoder), as the robot's
  plant::ArmModel arm;  // the robot's arm, armatures and payload removed (they are parameters)
  int payload_joint = -1;
  Eigen::Matrix3d payload_inertia_kg_m2 = Eigen::Matrix3d::Zero();  // about its COM
  double firmware_period_s = 0.001;
  bool quantize = true;
};

// Free rollout: q_out (joints × samples, joint-major) from the servo parameters (n blocks of
// kArmServoParams), the payload (kArmPayloadParams, ignored without a payload joint), the
// read delay [s] and the initial positions (n).
template <typename T>
void rollout_arm(const ArmRolloutSetup& setup, const ArmFitLog& log,
                 const std::vector<const T*>& servo, const T* payload, const T& read_delay_s,
                 const T* q0, T* q_out) {
  const plant::ArmModel& arm = setup.arm;
  const int n = arm.dof();
  const int sub =
      std::max(1, static_cast<int>(std::lround(log.period_s / setup.firmware_period_s)));
  const T dt = T(log.period_s / sub);
  plant::InertialParams<T> inertial;
  inertial.armature_kg_m2.resize(n);
  for (int j = 0; j < n; ++j) inertial.armature_kg_m2[j] = servo[j][kArmArmature];
  if (setup.payload_joint >= 0) {
    inertial.payload_joint = setup.payload_joint;
    inertial.payload_mass_kg = payload[kPayloadMass];
    inertial.payload_com_m = {payload[kPayloadComX], payload[kPayloadComY], payload[kPayloadComZ]};
    inertial.payload_inertia_kg_m2 = setup.payload_inertia_kg_m2.cast<T>();
  }
  std::vector<plant::ServoModel> firmware(static_cast<size_t>(n));
  std::vector<plant::MotorParams<T>> motor(static_cast<size_t>(n));
  std::vector<plant::FrictionParams<T>> friction(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    plant::ServoModel s = setup.servos[static_cast<size_t>(j)];
    s.firmware.p_gain_raw = static_cast<int>(std::lround(log.kp[static_cast<size_t>(j)]));
    firmware[static_cast<size_t>(j)] = s;
    const T* p = servo[j];
    motor[static_cast<size_t>(j)].torque_constant_nm_per_a = p[kArmBeta] / p[kArmAlpha];
    motor[static_cast<size_t>(j)].resistance_ohm = p[kArmBeta] / (p[kArmAlpha] * p[kArmAlpha]);
    friction[static_cast<size_t>(j)] = {p[kArmCoulomb], p[kArmCoulomb] + p[kArmStaticExcess],
                                        p[kArmStribeckV], p[kArmViscous]};
  }
  std::vector<plant::FirmwareState<T>> fw(static_cast<size_t>(n));
  plant::JointVector<T> q(n), v(n), tau(n), limit(n);
  Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, plant::kMaxJoints, 1> stuck;
  for (int j = 0; j < n; ++j) {
    q[j] = q0[j];
    v[j] = T(log.velocity0_rad_s[static_cast<size_t>(j)]);
  }
  // Positions at every firmware tick; the host reads them `read_delay_s` late.
  const int ticks = (log.samples - 1) * sub + 1;
  std::vector<T> history(static_cast<size_t>(n) * static_cast<size_t>(ticks));
  auto store = [&](int t) {
    for (int j = 0; j < n; ++j) history[static_cast<size_t>(j) * ticks + t] = q[j];
  };
  store(0);
  int t = 0;
  for (int k = 0; k + 1 < log.samples; ++k) {
    for (int s = 0; s < sub; ++s) {
      for (int j = 0; j < n; ++j) {
        const size_t js = static_cast<size_t>(j);
        const bool on = log.torque_on[js * log.samples + k] > 0.5;
        if (!on) {  // no motor torque; the gearbox's viscous friction acts all the same
          fw[js] = plant::FirmwareState<T>{};
          tau[j] = -friction[js].viscous_nm_s_per_rad * v[j];
          continue;
        }
        const double tick = firmware[js].rad_per_tick();
        const double goal =
            setup.quantize ? std::round(log.goal(j, k) / tick) * tick : log.goal(j, k);
        const T present = setup.quantize ? plant::round_ticks<T>(q[j] / T(tick)) * T(tick) : q[j];
        const T duty =
            plant::firmware_duty<T>(firmware[js], fw[js], T(goal), present, setup.quantize);
        tau[j] =
            plant::motor_torque_nm<T>(motor[js], duty, T(log.supply_v[js * log.samples + k]), v[j]);
        tau[j] -= friction[js].viscous_nm_s_per_rad * v[j];
      }
      const plant::JointMatrix<T> m = plant::mass_matrix<T>(arm, q, &inertial);
      const plant::JointVector<T> rhs = tau - plant::bias_torque<T>(arm, q, v, &inertial);
      for (int j = 0; j < n; ++j) {
        limit[j] = plant::dry_friction_nm<T>(friction[static_cast<size_t>(j)], v[j]) * dt;
      }
      plant::dry_friction_velocity<T>(m, m * v + dt * rhs, limit, v, stuck);
      for (int j = 0; j < n; ++j) {
        if (stuck[j]) {
          v[j] = T(0.0);  // held by stiction: at rest where it was, as the plant holds it
        } else {
          q[j] += dt * v[j];
        }
      }
      store(++t);
    }
  }
  for (int j = 0; j < n; ++j) {
    read_delayed<T>(history.data() + static_cast<size_t>(j) * ticks, log.samples, sub,
                    read_delay_s / dt, q_out + static_cast<size_t>(j) * log.samples);
  }
}

}  // namespace smc::identify::detail
