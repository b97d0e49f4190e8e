// Internal: the free rollout of a whole arm on one multi-joint log (issue 16): every joint's
// servo firmware model at the firmware rate, goal registers in whole ticks and the encoder
// through a smooth staircase (ArmRolloutSetup::Encoder), the
// rigid-body dynamics of the arm with its payload (plant::InertialParams), and the host's read
// delay. Templated on the scalar, so that Ceres differentiates the joint positions by every
// servo's parameters, the payload's and the log's initial state at once.
//
// It is the plant's model (the same firmware, motor, dynamics and coupled dry-friction impulse,
// plant::dry_friction_velocity), one integration step per firmware tick (ArmRolloutSetup::
// Integrator: the trapezoid in the velocity-proportional torques by default; eight in a tick
// where a joint's friction turns, ArmRolloutSetup::crossing_steps_per_tick) with the exact
// mass matrix at every step (the composite-rigid-body pass; the plant's inverse mass matrix for
// the friction is refreshed every 1e-6 rad). ArmRollout.ReproducesThePlantWithTheTrueParameters
// measures what is left against the plant; with the plant's Euler integrator and without
// rounding it is exact. bench/identify_bench times it.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include <ceres/jet.h>

#include "read_delay.h"
#include "smc/plant/arm_model.h"
#include "smc/plant/dry_friction.h"
#include "smc/plant/dynamics.h"
#include "smc/plant/friction.h"
#include "smc/plant/log.h"
#include "smc/plant/robot_description.h"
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

// A servo model's values in the parametrisation above (ArmServoIndex order).
inline std::vector<double> arm_servo_parameters(const plant::ServoModel& s) {
  const plant::MotorParams<>& m = s.motor;
  const double kt = m.torque_constant_nm_per_a, r = m.resistance_ohm;
  return {kt / r,
          kt * kt / r,
          m.armature_kg_m2,
          m.friction.coulomb_nm,
          m.friction.static_nm - m.friction.coulomb_nm,
          m.friction.stribeck_velocity_rad_s,
          m.friction.viscous_nm_s_per_rad};
}

// A recording of the plant (every joint of `robot`, uniform samples `period_s` apart) as the
// rollout reads it, each joint's firmware gain the robot file's (tests and benchmarks; the fit
// reads its logs through fit_log_common).
inline ArmFitLog arm_fit_log_of_recording(const plant::ServoLog& rec,
                                          const plant::RobotDescription& robot, double period_s) {
  ArmFitLog log;
  log.period_s = period_s;
  log.samples = static_cast<int>(rec.size());
  for (size_t j = 0; j < robot.servos.size(); ++j) {
    const plant::JointChannels& c = rec.joints[j];
    log.goal_rad.insert(log.goal_rad.end(), c.goal_rad.begin(), c.goal_rad.end());
    log.position_rad.insert(log.position_rad.end(), c.position_rad.begin(), c.position_rad.end());
    log.supply_v.insert(log.supply_v.end(), c.supply_voltage_v.begin(), c.supply_voltage_v.end());
    log.torque_on.insert(log.torque_on.end(), c.torque_enable.begin(), c.torque_enable.end());
    log.velocity0_rad_s.push_back(c.velocity_rad_s[0]);
    log.kp.push_back(robot.servos[j].servo.firmware.p_gain_raw);
  }
  return log;
}

// What does not change during a fit: the robot (its links, its servos' firmware and
// encoders), the payload's link and inertia, the firmware period and whether ticks are whole.
struct ArmRolloutSetup {
  std::vector<plant::ServoModel> servos;  // every joint's (firmware, encoder), as the robot's
  plant::ArmModel arm;  // the robot's arm, armatures and payload removed (they are parameters)
  int payload_joint = -1;
  Eigen::Matrix3d payload_inertia_kg_m2 = Eigen::Matrix3d::Zero();  // about its COM
  double firmware_period_s = 0.001;
  bool quantize = true;  // goal registers in whole ticks (what the host wrote: data)
  // The firmware's present position, which it compares with the goal in whole ticks:
  //  - kStaircase (the fit's): a smooth staircase, x − sin(2πx)/2π in ticks x. Flat at whole
  //    ticks and steep half-way between, so an arm that sits within half a tick of its
  //    (whole-tick) goal sees the firmware's dead band, and yet differentiable. With it and
  //    the goals in whole ticks the fit's residuals are white where the unrounded goals and
  //    encoder left them correlated (covariance inflation 1.04 against 1.72 on arm6 logs of a
  //    finely integrated plant; most of it is the goals' rounding: docs/identify.md). When the
  //    readings are whole ticks (a reading noise > 0, rollout_arm) the encoder is instead the
  //    expected reading at that noise, or at kStaircaseNoiseTicks if that is less (never
  //    smoother than the staircase): on a real servo the reading is the firmware's own present
  //    position, and the firmware's duty is linear in it but for the clamp, so its mean is the
  //    duty of the expected reading; the plant's firmware rounds the noise-free position, for
  //    which the sharpest staircase is the nearest. It took cool3's base viscous friction from
  //    −2.4% to −1.2% on noise-free logs, from −2.5% to −1.7% on average at 0.1 mrad of noise
  //    (docs/identify.md, "Whole arm");
  //  - kContinuous: the position as it is (the staircase's mean);
  //  - kWholeTicks: rounded, as the plant does: exact, but the rollout is then piecewise
  //    constant in the parameters, and Levenberg–Marquardt rejected half its steps (13 of 26 on
  //    seed 1 of the cool3 validation) and stopped on its step tolerance. Tests only.
  // Without `quantize` the encoder is continuous whatever this says.
  enum class Encoder { kStaircase, kContinuous, kWholeTicks };
  Encoder encoder = Encoder::kStaircase;
  // How a firmware tick is integrated (one step per tick, the duty held over it, as the
  // firmware holds it):
  //  - kTrapezoidal (the fit's): the velocity-proportional torques (back-EMF β q̇, viscous
  //    b q̇) by the trapezoid rule, M (v₁ − v₀) = dt (τ − h − D (v₀ + v₁)/2), D = diag(β + b),
  //    positions q₁ = q₀ + dt (v₀ + v₁)/2: second order in what is fast (the servo's electrical
  //    damping, J/β ≈ 27 ms for cool3, is 27 ticks). M, the bias torque h and the dry friction
  //    at the tick's midpoint as predicted from the two last velocities, v½ = v₀ + (v₀ − v₋₁)/2,
  //    q½ = q₀ + dt v½/2: second order in the posture and the Stribeck curve too, for nothing
  //    (the one evaluation per tick is only moved; at the tick's start they left 0.04–0.25 mrad
  //    against a finely integrated plant, 1.7–9 times what the midpoint leaves, and biased arm6's
  //    yaw armature by −3.4% and its friction by up to 6%:
  //    ArmRollout.TrapezoidFollowsAFinelyIntegrated...);
  //  - kSemiImplicitEuler: v₁ = v₀ + dt M⁻¹ (τ − h), q₁ = q₀ + dt v₁, everything at the tick's
  //    start (first order: Bullet's own scheme, which the plant also runs;
  //    ArmRollout.MatchesThePlantsEulerIntegrator... checks the model against it to rounding).
  // At 1 kHz the Euler scheme's damping error biased the fit by several percent (R +3%,
  // payload −6% on the validation of docs/identify.md).
  enum class Integrator { kTrapezoidal, kSemiImplicitEuler };
  Integrator integrator = Integrator::kTrapezoidal;
  // A tick in which a joint's velocity changes sign, or a joint comes to rest or breaks away,
  // is integrated again in this many steps (the duty held; 1: never). Its dry friction turns
  // within the tick, and one step applies the friction of the tick's end to all of it, a
  // first-order error that the servo's loop corrects while the torque is on but a coasting
  // joint keeps: arm6's yaw, coasting 0.4 s beside the other joints' multi-sine after a
  // reversal, drifted 0.18 mrad off a finely integrated plant in one step, < 0.009 in eight
  // (ArmRollout.ACoastingJointFollowsTheFinePlant...). Trapezoid only.
  int crossing_steps_per_tick = 8;
};

// The smallest reading noise the expected reading takes [ticks]: below, its staircase is too
// steep for the fit (its slope between ticks grows as 1/σ) and too many harmonics are needed.
inline constexpr double kMinReadingNoiseTicks = 0.05;
// The noise [ticks] whose expected reading has the staircase x − sin(2πx)/2π's first harmonic,
// e^(−2π²σ²)/π = 1/2π: σ = √(ln 2 / 2π²) ≈ 0.187. The encoder is never smoother.
inline const double kStaircaseNoiseTicks =
    std::sqrt(std::log(2.0) / (2.0 * std::numbers::pi * std::numbers::pi));

// The number of derivatives of a ceres::Jet (0 for any other scalar).
template <typename T>
struct JetDerivatives {
  static constexpr int value = 0;
};
template <int D>
struct JetDerivatives<ceres::Jet<double, D>> {
  static constexpr int value = D;
};

// The value of a scalar or of a ceres::Jet.
inline double scalar_part(double x) {
  return x;
}
template <int D>
double scalar_part(const ceres::Jet<double, D>& x) {
  return x.a;
}

// E[round(x + n)] for n ~ N(0, σ²), x and σ in ticks: x plus the sawtooth round(x) − x =
// Σ_k (−1)^k sin(2πkx)/(kπ) smoothed by the noise, each harmonic by its characteristic
// function e^(−2π²k²σ²); harmonics kept while e^(−2π²k²σ²)/(kπ) exceeds 1e-9 (σ = 0.05: 18,
// 0.1: 9, 0.33: 2). Its slope is 0 where the noise rarely moves the reading off a whole tick and
// steep half-way between (at σ = 0.1 tick about 4); for σ ≥ 0.5 it is x to 0.003 tick. The
// harmonics' weights and their σ-derivatives are computed once per σ.
template <typename T>
class ExpectedReading {
 public:
  explicit ExpectedReading(const T& sigma_ticks) {
    constexpr double kPi = std::numbers::pi;
    const double sigma = scalar_part(sigma_ticks);
    const double a = 2.0 * kPi * kPi * sigma * sigma;
    for (int k = 1; k <= kMaxHarmonics; ++k) {
      const double weight = std::exp(-a * k * k) / (k * kPi);
      if (weight < 1e-9) break;
      const double sign = (k % 2 == 0) ? 1.0 : -1.0;
      weight_[static_cast<size_t>(harmonics_)] = sign * weight;
      // ∂w/∂σ = −4π² k² σ w
      weight_by_sigma_[static_cast<size_t>(harmonics_)] =
          -4.0 * kPi * kPi * k * k * sigma * sign * weight;
      ++harmonics_;
    }
    if constexpr (JetDerivatives<T>::value > 0) sigma_derivatives_ = sigma_ticks.v;
  }
  // The weights are numbers and their σ-derivatives one more sum: the Jet products carry the
  // position's derivatives only (the σ column is added once, ∂/∂σ Σ w_k sin(2πkx) σ̇).
  T operator()(const T& x) const {
    using std::cos;
    using std::sin;
    const T angle = T(2.0 * std::numbers::pi) * x;
    const T c1 = cos(angle);
    T s_prev(0.0), s_k = sin(angle), sum(0.0);  // sin((k − 1)·angle), sin(k·angle)
    double by_sigma = 0.0;
    for (int k = 0; k < harmonics_; ++k) {
      sum += weight_[static_cast<size_t>(k)] * s_k;
      by_sigma += weight_by_sigma_[static_cast<size_t>(k)] * scalar_part(s_k);
      const T s_next =
          T(2.0) * c1 * s_k - s_prev;  // sin((k + 1)θ) = 2 cos θ sin kθ − sin((k − 1)θ)
      s_prev = s_k;
      s_k = s_next;
    }
    if constexpr (JetDerivatives<T>::value > 0) sum.v += by_sigma * sigma_derivatives_;
    return x + sum;
  }

 private:
  static constexpr int kMaxHarmonics = 64;
  std::array<double, kMaxHarmonics> weight_{}, weight_by_sigma_{};
  int harmonics_ = 0;
  std::conditional_t<(JetDerivatives<T>::value > 0),
                     Eigen::Matrix<double, std::max(JetDerivatives<T>::value, 1), 1>, char>
      sigma_derivatives_{};
};

template <typename T>
T expected_reading_ticks(const T& x, double sigma_ticks) {
  return ExpectedReading<T>(T(sigma_ticks))(x);
}

// A smooth staircase through the whole ticks: x − sin(2πx)/2π for x in ticks. It equals x at
// whole and half ticks, its slope is 0 at whole ticks and 2 half-way (ArmRolloutSetup::Encoder).
template <typename T>
T staircase_ticks(const T& x) {
  using std::sin;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  return x - sin(T(kTwoPi) * x) / T(kTwoPi);
}

// The mass matrix and the bias torque of an N-joint arm in the fit's Jets of D derivatives,
// by the chain rule through the few quantities they depend on: M(q, J_a, payload) and
// h(q, q̇, J_a, payload) are evaluated on small Jets of those 2N + 4 and 3N + 4 inputs (each
// seeded with one unit derivative), and their derivatives carried to the D outer ones by one
// matrix product, ∂M/∂p = Σ_k ∂M/∂x_k · ∂x_k/∂p. The same values and derivatives as the
// dynamics in the outer Jets (ArmRollout.LiftedDynamicsMatchTheDirectJets), at a fraction of
// the cost: the composite-rigid-body and Newton–Euler passes carry 10 and 13 derivatives
// instead of 26 for cool3 (bench/identify_bench times both).
template <int N, int D>
class LiftedArmDynamics {
 public:
  using Outer = ceres::Jet<double, D>;
  static constexpr int kMassInputs = 2 * N + kArmPayloadParams;  // q, J_a, payload
  static constexpr int kBiasInputs = 3 * N + kArmPayloadParams;  // q, q̇, J_a, payload
  using MassJet = ceres::Jet<double, kMassInputs>;
  using BiasJet = ceres::Jet<double, kBiasInputs>;

  LiftedArmDynamics(const plant::ArmModel& arm, const plant::InertialParams<Outer>& outer)
      : arm_(arm) {
    mass_inputs_.setZero();
    bias_inputs_.setZero();
    mass_params_.armature_kg_m2.resize(N);
    bias_params_.armature_kg_m2.resize(N);
    for (int j = 0; j < N; ++j) {
      const Outer& a = outer.armature_kg_m2[j];
      mass_params_.armature_kg_m2[j] = MassJet(a.a, N + j);
      bias_params_.armature_kg_m2[j] = BiasJet(a.a, 2 * N + j);
      mass_inputs_.row(N + j) = a.v.transpose();
      bias_inputs_.row(2 * N + j) = a.v.transpose();
    }
    if (outer.payload_joint >= 0) {
      const Outer* p[kArmPayloadParams] = {&outer.payload_mass_kg, &outer.payload_com_m[0],
                                           &outer.payload_com_m[1], &outer.payload_com_m[2]};
      MassJet pm[kArmPayloadParams];
      BiasJet pb[kArmPayloadParams];
      for (int k = 0; k < kArmPayloadParams; ++k) {
        pm[k] = MassJet(p[k]->a, 2 * N + k);
        pb[k] = BiasJet(p[k]->a, 3 * N + k);
        mass_inputs_.row(2 * N + k) = p[k]->v.transpose();
        bias_inputs_.row(3 * N + k) = p[k]->v.transpose();
      }
      mass_params_.payload_joint = bias_params_.payload_joint = outer.payload_joint;
      mass_params_.payload_mass_kg = pm[0];
      bias_params_.payload_mass_kg = pb[0];
      mass_params_.payload_com_m = {pm[1], pm[2], pm[3]};
      bias_params_.payload_com_m = {pb[1], pb[2], pb[3]};
      Eigen::Matrix3d inertia;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) inertia(r, c) = outer.payload_inertia_kg_m2(r, c).a;
      }
      mass_params_.payload_inertia_kg_m2 = inertia.cast<MassJet>();
      bias_params_.payload_inertia_kg_m2 = inertia.cast<BiasJet>();
    }
  }

  // M(q) (N × N) and C(q, q̇) q̇ + G(q) (N) in the outer Jets.
  void evaluate(const plant::JointVector<Outer>& q, const plant::JointVector<Outer>& v,
                plant::JointMatrix<Outer>& m, plant::JointVector<Outer>& h) {
    plant::JointVector<MassJet> qm(N);
    plant::JointVector<BiasJet> qb(N), vb(N);
    for (int j = 0; j < N; ++j) {
      qm[j] = MassJet(q[j].a, j);
      qb[j] = BiasJet(q[j].a, j);
      vb[j] = BiasJet(v[j].a, N + j);
      mass_inputs_.row(j) = q[j].v.transpose();
      bias_inputs_.row(j) = q[j].v.transpose();
      bias_inputs_.row(N + j) = v[j].v.transpose();
    }
    const plant::JointMatrix<MassJet> mi = plant::mass_matrix<MassJet>(arm_, qm, &mass_params_);
    const plant::JointVector<BiasJet> hi = plant::bias_torque<BiasJet>(arm_, qb, vb, &bias_params_);
    Eigen::Matrix<double, N * N, kMassInputs> dm;
    Eigen::Matrix<double, N, kBiasInputs> dh;
    for (int r = 0; r < N; ++r) {
      for (int c = 0; c < N; ++c) dm.row(r * N + c) = mi(r, c).v.transpose();
      dh.row(r) = hi[r].v.transpose();
    }
    const Eigen::Matrix<double, N * N, D> mo = dm * mass_inputs_;
    const Eigen::Matrix<double, N, D> ho = dh * bias_inputs_;
    m.resize(N, N);
    h.resize(N);
    for (int r = 0; r < N; ++r) {
      for (int c = 0; c < N; ++c) {
        m(r, c).a = mi(r, c).a;
        m(r, c).v = mo.row(r * N + c).transpose();
      }
      h[r].a = hi[r].a;
      h[r].v = ho.row(r).transpose();
    }
  }

 private:
  const plant::ArmModel& arm_;
  plant::InertialParams<MassJet> mass_params_;
  plant::InertialParams<BiasJet> bias_params_;
  // ∂x_k/∂p: row k is input k's outer derivatives (the positions' and velocities' rows are
  // refreshed at every evaluation, the armatures' and the payload's are constant).
  Eigen::Matrix<double, kMassInputs, D> mass_inputs_;
  Eigen::Matrix<double, kBiasInputs, D> bias_inputs_;
};

// Noise in the firmware's encoder, for a replica of a log made by the fit's own rollout
// (WholeArmOptions::simulated_deviation_replicas): at every firmware tick each joint's encoder
// reads its position plus Gaussian noise of this standard deviation [rad], rounded to whole
// ticks; the firmware acts on that reading and the host reads it, as the plant's firmware does
// with PlantOptions::encoder_noise_in_firmware. Doubles only.
struct FirmwareNoise {
  double stddev_rad = 0.0;
  std::mt19937_64 rng;
};

// Free rollout: q_out (joints × samples, joint-major) from the servo parameters (n blocks of
// kArmServoParams), the payload (kArmPayloadParams, ignored without a payload joint), the
// read delay [s], the initial positions (n) and the reading noise [rad]: what the rollout's
// readings are compared with the logged ones as. Null or ≤ 0: the delayed position itself
// (continuous); > 0: the expected value of a reading rounded to whole ticks after Gaussian
// noise of this standard deviation (ExpectedReading; at least kMinReadingNoiseTicks of the
// joint's tick), the staircase encoder likewise (ArmRolloutSetup::Encoder). A servo whose
// reading sits still on one tick (the shared XL330 logs at rest) rounds an almost noise-free
// position: compared as continuous, the rounding's sawtooth biased the whole-arm fit (payload
// +4.7% on cool3's validation logs without noise, +3.6% with 0.1 mrad). With N (the joint
// count, known at compile time) and T a Jet, the dynamics are differentiated through
// LiftedArmDynamics; otherwise directly in T (the reference the lifted path is tested against).
// `position_offset_rad` (n, null: zeros): each joint's encoder offset, what its reading is
// ahead of the joint's angle in the robot file's kinematics (a calibration error). The rollout
// runs in the encoders' frame, as the firmware and the logs do; the dynamics (M, h) are taken
// at the positions less the offsets (plant::PlantOptions::encoder_offset_rad simulates it).
// `firmware_noise` (null: none; T double only): the readings are instead the noisy whole ticks
// of FirmwareNoise, the firmware acting on them, taken at the read delay's nearest tick.
template <typename T, int N = 0>
void rollout_arm(const ArmRolloutSetup& setup, const ArmFitLog& log,
                 const std::vector<const T*>& servo, const T* payload, const T& read_delay_s,
                 const T* q0, T* q_out, const T* reading_noise_rad = nullptr,
                 const T* position_offset_rad = nullptr, FirmwareNoise* firmware_noise = nullptr) {
  const plant::ArmModel& arm = setup.arm;
  const int n = arm.dof();
  constexpr bool kLifted = N > 0 && JetDerivatives<T>::value > 0;
  if (N > 0 && n != N) throw std::logic_error("rollout_arm: compiled for another joint count");
  const int sub =
      std::max(1, static_cast<int>(std::lround(log.period_s / setup.firmware_period_s)));
  const T dt = T(log.period_s / sub);
  long integrated = 0;   // steps made so far
  double last_step = 1;  // the last step's length in ticks (v₋₁ is that far back)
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
  plant::JointVector<T> q(n), v(n), tau(n), limit(n), h(n);
  plant::JointMatrix<T> m(n, n);
  using Lifted = LiftedArmDynamics<std::max(N, 1), std::max(JetDerivatives<T>::value, 1)>;
  std::optional<Lifted> lifted;
  if constexpr (kLifted) lifted.emplace(arm, inertial);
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
  // FirmwareNoise: each tick's noisy whole-tick readings, what the firmware and the host read.
  std::vector<double> noisy_history;
  std::vector<double> noisy_present(static_cast<size_t>(n));
  std::normal_distribution<double> unit_normal;
  auto read_noisy = [&](int tick_index) {
    if constexpr (std::is_same_v<T, double>) {
      for (int j = 0; j < n; ++j) {
        const double tick = setup.servos[static_cast<size_t>(j)].rad_per_tick();
        const double x = q[j] + firmware_noise->stddev_rad * unit_normal(firmware_noise->rng);
        const double reading = std::round(x / tick) * tick;
        noisy_present[static_cast<size_t>(j)] = reading;
        noisy_history[static_cast<size_t>(j) * ticks + tick_index] = reading;
      }
    }
  };
  if (firmware_noise != nullptr) {
    if constexpr (!std::is_same_v<T, double>) {
      throw std::logic_error("rollout_arm: firmware noise in doubles only");
    } else {
      noisy_history.resize(history.size());
      read_noisy(0);
    }
  }
  const bool trapezoidal = setup.integrator == ArmRolloutSetup::Integrator::kTrapezoidal;
  plant::JointVector<T> damping(n), v_end(n);           // D = β + b [N·m·s/rad] (trapezoid)
  plant::JointVector<T> v_last(n), v_mid(n), q_mid(n);  // v₋₁, v½, q½ (trapezoid)
  plant::JointVector<T> offset(n), q_dyn(n);            // the encoders' offsets; q½ less them
  for (int j = 0; j < n; ++j)
    offset[j] = position_offset_rad != nullptr ? position_offset_rad[j] : T(0.0);
  using Encoder = ArmRolloutSetup::Encoder;
  const Encoder encoder = setup.quantize ? setup.encoder : Encoder::kContinuous;
  const bool whole = encoder == Encoder::kWholeTicks;
  // The readings in whole ticks after this noise [rad] (≤ 0: continuous): each joint's expected
  // reading (its weights once per σ), the encoder's too when it is the staircase.
  const T noise = reading_noise_rad != nullptr ? *reading_noise_rad : T(0.0);
  const bool rounded_readings = scalar_part(noise) > 0.0;
  std::vector<std::optional<ExpectedReading<T>>> reading(static_cast<size_t>(n)),
      encoder_reading(static_cast<size_t>(n));
  const bool expected_encoder = encoder == Encoder::kStaircase && rounded_readings;
  if (rounded_readings) {
    for (int j = 0; j < n; ++j) {
      T sigma = noise / T(firmware[static_cast<size_t>(j)].rad_per_tick());
      // The floor (with a margin for the division's rounding, so that a fitted noise on its
      // lower bound, the floor itself, keeps its derivative).
      if (scalar_part(sigma) < kMinReadingNoiseTicks * (1.0 - 1e-9))
        sigma = T(kMinReadingNoiseTicks);
      reading[static_cast<size_t>(j)].emplace(sigma);
      if (expected_encoder) {
        encoder_reading[static_cast<size_t>(j)].emplace(
            scalar_part(sigma) > kStaircaseNoiseTicks ? T(kStaircaseNoiseTicks) : sigma);
      }
    }
  }
  // One tick in `steps` integration steps, the duty held.
  auto integrate = [&](int steps) {
    const T hdt = dt / T(steps);
    for (int step = 0; step < steps; ++step, ++integrated) {
      // Where M, h and the dry friction are taken (ArmRolloutSetup::Integrator): the step's
      // midpoint for the trapezoid (from the second step on: the first has no v₋₁), its start
      // for Euler.
      if (trapezoidal && integrated > 0) {
        v_mid = v + T(0.5 / (steps * last_step)) * (v - v_last);
        q_mid = q + T(0.5) * hdt * v_mid;
      } else {
        v_mid = v;
        q_mid = q;
      }
      v_last = v;
      q_dyn = q_mid - offset;  // the joints' angles in the kinematics
      if constexpr (kLifted) {
        lifted->evaluate(q_dyn, v_mid, m, h);
      } else {
        m = plant::mass_matrix<T>(arm, q_dyn, &inertial);
        h = plant::bias_torque<T>(arm, q_dyn, v_mid, &inertial);
      }
      for (int j = 0; j < n; ++j) {
        limit[j] = plant::dry_friction_nm<T>(friction[static_cast<size_t>(j)], v_mid[j]) * hdt;
      }
      if (trapezoidal) {
        // (M + dt/2 D) v₁ = (M − dt/2 D) v₀ + dt (τ − h) + p, p the dry-friction impulse.
        plant::JointMatrix<T> a = m;
        plant::JointVector<T> momentum = m * v + hdt * (tau - h);
        for (int j = 0; j < n; ++j) {
          const T half = T(0.5) * hdt * damping[j];
          a(j, j) += half;
          momentum[j] -= half * v[j];
        }
        plant::dry_friction_velocity<T>(a, momentum, limit, v_end, stuck);
        for (int j = 0; j < n; ++j) {
          if (stuck[j]) {
            v[j] = T(0.0);  // held by stiction: at rest where it was, as the plant holds it
          } else {
            q[j] += T(0.5) * hdt * (v[j] + v_end[j]);
            v[j] = v_end[j];
          }
        }
      } else {
        plant::dry_friction_velocity<T>(m, m * v + hdt * (tau - h), limit, v, stuck);
        for (int j = 0; j < n; ++j) {
          if (stuck[j]) {
            v[j] = T(0.0);
          } else {
            q[j] += hdt * v[j];
          }
        }
      }
      last_step = 1.0 / steps;
    }
  };
  // A tick in which a joint reverses, stops or breaks away is integrated again, finer
  // (ArmRolloutSetup::crossing_steps_per_tick).
  const int crossing_steps = trapezoidal ? std::max(1, setup.crossing_steps_per_tick) : 1;
  plant::JointVector<T> q_start(n), v_start(n), v_last_start(n);
  for (int k = 0; k + 1 < log.samples; ++k) {
    for (int s = 0; s < sub; ++s) {
      for (int j = 0; j < n; ++j) {
        const size_t js = static_cast<size_t>(j);
        const bool on = log.torque_on[js * log.samples + k] > 0.5;
        const T& viscous = friction[js].viscous_nm_s_per_rad;
        if (!on) {  // no motor torque; the gearbox's viscous friction acts all the same
          fw[js] = plant::FirmwareState<T>{};
          tau[j] = trapezoidal ? T(0.0) : T(-viscous * v[j]);
          damping[j] = viscous;
          continue;
        }
        const double tick = firmware[js].rad_per_tick();
        const double goal =
            setup.quantize ? std::round(log.goal(j, k) / tick) * tick : log.goal(j, k);
        T present = q[j];
        if (firmware_noise != nullptr) {
          if constexpr (std::is_same_v<T, double>) present = noisy_present[js];
        } else if (whole) {
          present = plant::round_ticks<T>(q[j] / T(tick)) * T(tick);
        } else if (expected_encoder) {
          present = (*encoder_reading[js])(q[j] / T(tick)) * T(tick);
        } else if (encoder == Encoder::kStaircase) {
          present = staircase_ticks<T>(q[j] / T(tick)) * T(tick);
        }
        const T duty = plant::firmware_duty<T>(firmware[js], fw[js], T(goal), present,
                                               whole || firmware_noise != nullptr);
        const T supply(log.supply_v[js * log.samples + k]);
        if (trapezoidal) {  // α V u; the back-EMF −β q̇ and the viscous −b q̇ through D
          tau[j] = servo[j][kArmAlpha] * duty * supply;
          damping[j] = servo[j][kArmBeta] + viscous;
        } else {
          tau[j] = plant::motor_torque_nm<T>(motor[js], duty, supply, v[j]) - viscous * v[j];
        }
      }
      q_start = q;
      v_start = v;
      v_last_start = v_last;
      const long integrated_start = integrated;
      const double last_step_start = last_step;
      integrate(1);
      bool crossed = false;
      for (int j = 0; j < n; ++j) {
        const double v0 = scalar_part(v_start[j]), v1 = scalar_part(v[j]);
        crossed |= v0 * v1 < 0.0 || ((v0 == 0.0) != (v1 == 0.0));
      }
      if (crossed && crossing_steps > 1) {
        q = q_start;
        v = v_start;
        v_last = v_last_start;
        integrated = integrated_start;
        last_step = last_step_start;
        integrate(crossing_steps);
      }
      store(++t);
      if (firmware_noise != nullptr) read_noisy(t);
    }
  }
  if (firmware_noise != nullptr) {
    if constexpr (std::is_same_v<T, double>) {
      const double delay_ticks = std::round(read_delay_s / dt);  // as the plant's latency
      for (int j = 0; j < n; ++j) {
        read_delayed<double>(noisy_history.data() + static_cast<size_t>(j) * ticks, log.samples,
                             sub, delay_ticks, q_out + static_cast<size_t>(j) * log.samples);
      }
    }
    return;
  }
  for (int j = 0; j < n; ++j) {
    T* out = q_out + static_cast<size_t>(j) * log.samples;
    read_delayed<T>(history.data() + static_cast<size_t>(j) * ticks, log.samples, sub,
                    read_delay_s / dt, out);
    if (rounded_readings) {  // the reading in whole ticks
      const double tick = firmware[static_cast<size_t>(j)].rad_per_tick();
      const ExpectedReading<T>& r = *reading[static_cast<size_t>(j)];
      for (int k = 0; k < log.samples; ++k) out[k] = r(out[k] / T(tick)) * T(tick);
    }
  }
}

}  // namespace smc::identify::detail
