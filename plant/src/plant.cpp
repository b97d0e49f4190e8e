#include "smc/plant/plant.h"

#include "smc/plant/dry_friction.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <LinearMath/btAlignedObjectArray.h>
#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "bullet_multibody.h"
#include "smc/plant/dynamics.h"

static_assert(sizeof(btScalar) == sizeof(double),
              "smc::plant needs Bullet in double precision (pkg-config bullet-float64)");

namespace smc::plant {

void PlantOptions::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    throw PlantOptionsError(field, why);
  };
  if (substeps_per_tick < 1 || substeps_per_tick > 1000) {
    bad("substeps_per_tick", fmt::format("{}, expected 1..1000", substeps_per_tick));
  }
  if (!(bus_latency_s >= 0.0 && bus_latency_s <= 1.0)) {
    bad("bus_latency_s", fmt::format("{} s, expected 0..1 s", bus_latency_s));
  }
  if (!(position_noise_rad >= 0.0 && std::isfinite(position_noise_rad))) {
    bad("position_noise_rad", fmt::format("{}, expected >= 0", position_noise_rad));
  }
  if (integrator != Integrator::kHeun && integrator != Integrator::kSemiImplicitEuler) {
    bad("integrator", "unknown integrator");
  }
  if (!(velocity_noise_rad_s >= 0.0 && std::isfinite(velocity_noise_rad_s))) {
    bad("velocity_noise_rad_s", fmt::format("{}, expected >= 0", velocity_noise_rad_s));
  }
}

PlantModel::PlantModel(RobotDescription robot, PlantOptions options)
    : robot_(std::move(robot)), options_(options) {
  options_.validate();
  arm_ = robot_.arm_with_payload();
  if (robot_.servos.size() != static_cast<size_t>(arm_.dof())) {
    throw std::invalid_argument("PlantModel: one servo per joint is required");
  }
  firmware_rate_hz_ = robot_.servos.front().servo.firmware.rate_hz;
  for (const JointServo& s : robot_.servos) {
    if (s.servo.firmware.rate_hz != firmware_rate_hz_) {
      throw std::invalid_argument(fmt::format(
          "PlantModel: joint '{}' runs its firmware at {} Hz, the others at {} Hz; the plant "
          "needs one firmware rate",
          s.joint_name, s.servo.firmware.rate_hz, firmware_rate_hz_));
    }
  }
  latency_ticks_ = static_cast<int>(std::lround(options_.bus_latency_s * firmware_rate_hz_));
  const int n = arm_.dof();
  encoder_offset_ = JointVectord::Zero(n);
  const std::vector<double>& off = options_.encoder_offset_rad;
  if (!off.empty()) {
    if (off.size() != static_cast<size_t>(n)) {
      throw PlantOptionsError("encoder_offset_rad",
                              fmt::format("{} values for {} joints", off.size(), n));
    }
    for (int i = 0; i < n; ++i) {
      const double x = off[static_cast<size_t>(i)];
      if (!(std::abs(x) <= 0.5)) {
        throw PlantOptionsError("encoder_offset_rad",
                                fmt::format("{} rad for joint '{}', expected -0.5..0.5 rad", x,
                                            robot_.servos[static_cast<size_t>(i)].joint_name));
      }
      encoder_offset_[i] = x;
    }
  }
}

// ------------------------------------------------------------------ Bullet side

struct Plant::Bullet {
  std::unique_ptr<btMultiBody> body;
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  // Inverse mass matrix (from Bullet's articulated-body factorisation) and friction work.
  JointMatrixd inverse_mass;
  std::vector<btScalar> unit_force, response, delta_v;
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
};

namespace {

btVector3 bt(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

}  // namespace

Plant::Plant(const PlantModel& model) : model_(&model), bullet_(std::make_unique<Bullet>()) {
  const int n = model.dof();
  bullet_->body = build_multibody(model.arm());
  bullet_->inverse_mass = JointMatrixd::Zero(n, n);
  bullet_->unit_force.assign(6 + n, 0.0);
  bullet_->response.assign(6 + n, 0.0);
  bullet_->delta_v.assign(6 + n, 0.0);
  bullet_->rng.seed(model.options().seed);
  firmware_.resize(n);
  torque_enabled_.assign(n, 1);
  Measurement blank;
  blank.position_rad = blank.velocity_rad_s = blank.duty = JointVectord::Zero(n);
  samples_.assign(model.latency_ticks() + 1, blank);
  JointVectord home = JointVectord::Zero(n);
  for (int i = 0; i < n; ++i) home[i] = model.robot().home_rad[i];
  reset(home, JointVectord::Zero(n));
}

Plant::~Plant() = default;
Plant::Plant(Plant&&) noexcept = default;
Plant& Plant::operator=(Plant&&) noexcept = default;

void Plant::reset(const JointVectord& q0, const JointVectord& qd0) {
  const int n = model_->dof();
  if (q0.size() != n || qd0.size() != n) {
    throw std::invalid_argument(fmt::format("Plant::reset: expected {} joints", n));
  }
  q_ = q0;
  qd_ = qd0;
  goal_ = q0 + model_->encoder_offset_rad();
  duty_ = motor_torque_ = friction_torque_ = external_ = JointVectord::Zero(n);
  last_acceleration_ = JointVectord::Zero(n);
  encoder_rad_ = q0 + model_->encoder_offset_rad();
  set_bullet_state(q0, qd0);
  for (int i = 0; i < n; ++i) {
    firmware_[i] = FirmwareState<double>{};
    torque_enabled_[i] = 1;
  }
  // Inverse mass matrix at the initial state (used to decide where friction needs the
  // implicit treatment until the first implicit step refreshes it).
  JointVectord a0;
  bullet_acceleration(q0, qd0, nullptr, a0);
  refresh_inverse_mass(q0);
  set_bullet_state(q0, qd0);
  time_s_ = 0.0;
  step_count_ = 0;
  bullet_->rng.seed(model_->options().seed);
  bullet_->normal.reset();
  sample_head_ = 0;
  record_sample();
  for (Measurement& m : samples_) m = samples_[sample_head_];  // history: the initial state
}

void Plant::set_goal_positions(const JointVectord& goal_rad) noexcept {
  for (int i = 0; i < model_->dof(); ++i) {
    if (std::isfinite(goal_rad[i])) goal_[i] = goal_rad[i];
  }
}

void Plant::set_torque_enabled(int joint, bool enabled) noexcept {
  if (joint < 0 || joint >= model_->dof()) return;
  if (enabled && !torque_enabled_[joint]) firmware_[joint] = FirmwareState<double>{};
  torque_enabled_[joint] = enabled ? 1 : 0;
}

void Plant::set_external_torque(const JointVectord& torque_nm) noexcept {
  for (int i = 0; i < model_->dof(); ++i) {
    external_[i] = std::isfinite(torque_nm[i]) ? torque_nm[i] : 0.0;
  }
}

const Measurement& Plant::measurement() const noexcept {
  // The oldest sample in the ring is exactly latency_ticks old.
  const int size = static_cast<int>(samples_.size());
  return samples_[(sample_head_ + 1) % size];
}

void Plant::record_sample() noexcept {
  const int n = model_->dof();
  const PlantOptions& opt = model_->options();
  sample_head_ = (sample_head_ + 1) % static_cast<int>(samples_.size());
  Measurement& m = samples_[sample_head_];
  m.sample_time_s = time_s_;
  for (int i = 0; i < n; ++i) {
    const ServoModel& s = model_->robot().servos[i].servo;
    double q = q_[i] + model_->encoder_offset_rad()[i], qd = qd_[i];
    if (opt.position_noise_rad > 0.0) q += opt.position_noise_rad * bullet_->normal(bullet_->rng);
    encoder_rad_[i] = q;  // before its rounding; the firmware's next tick reads it (if told to)
    if (opt.velocity_noise_rad_s > 0.0) {
      qd += opt.velocity_noise_rad_s * bullet_->normal(bullet_->rng);
    }
    if (opt.quantize) {
      q = std::round(q / s.rad_per_tick()) * s.rad_per_tick();
      qd = std::round(qd / s.velocity_unit_rad_s) * s.velocity_unit_rad_s;
    }
    m.position_rad[i] = q;
    m.velocity_rad_s[i] = qd;
    m.duty[i] = duty_[i];
  }
}

void Plant::firmware_tick() noexcept {
  const int n = model_->dof();
  const bool quantize = model_->options().quantize;
  for (int i = 0; i < n; ++i) {
    const ServoModel& s = model_->robot().servos[i].servo;
    if (!torque_enabled_[i] || !model_->options().servos_enabled) {
      duty_[i] = 0.0;
      continue;
    }
    // The firmware compares whole ticks: the goal register and the encoder both hold integers.
    // Its encoder is the noise-free position, or the noisy one the host reads (the last
    // sample, taken at this tick's time).
    double goal = goal_[i];
    double present = model_->options().encoder_noise_in_firmware
                         ? encoder_rad_[i]
                         : q_[i] + model_->encoder_offset_rad()[i];
    if (quantize) {
      goal = std::round(goal / s.rad_per_tick()) * s.rad_per_tick();
      present = std::round(present / s.rad_per_tick()) * s.rad_per_tick();
    }
    duty_[i] = firmware_duty(s, firmware_[i], goal, present, quantize);
  }
}

namespace {

// The inverse mass matrix used by the friction solve is recomputed once the arm has moved this
// far from where it was last computed (its entries change by about that fraction). The
// friction impulses reach every joint through it, and a joint coasting with its torque off
// integrates what a stale one gets wrong: at 0.01 rad, arm6's yaw coasting 0.4 s beside the
// other joints' multi-sine drifted 0.3 mrad off the arm as integrated with a fresh one (0.04 at
// this threshold), and cool3's coasting base lost 0.021% more momentum than its dry friction
// takes (0.006%; Stiction.ACoastingYawLosesExactlyItsDryFrictionImpulse). Refreshing it in
// every step that moves costs `smc simulate --robot arm6 --trajectory multisine --duration 14
// --substeps 10` 12% more time (docs/plant.md).
constexpr double kInverseMassRefreshRad = 1e-6;

}  // namespace

void Plant::refresh_inverse_mass(const JointVectord& q) noexcept {
  Bullet& b = *bullet_;
  const int n = model_->dof();
  for (int c = 0; c < n; ++c) {
    b.unit_force[6 + c] = 1.0;
    b.body->calcAccelerationDeltasMultiDof(b.unit_force.data(), b.response.data(), b.scratch_r,
                                           b.scratch_v);
    b.unit_force[6 + c] = 0.0;
    for (int r = 0; r < n; ++r) b.inverse_mass(r, c) = b.response[6 + r];
  }
  inverse_mass_q_ = q;
}

// A joint past one of its limits and still moving outwards hits the end stop: the joint-space
// impulse p on the set S of such joints that leaves them at rest, A_SS p = −v_S (A the inverse
// mass matrix, so the other joints feel the reaction through A_{·S} p), and the joint is put
// back on its limit (so is one that crossed it within the step and turned back). A stop only
// pushes: a joint whose impulse would pull it onto its stop leaves S, and joints the reaction
// drives into a stop join it; the impulse is solved again (at most 2n rounds). An inelastic impact
// takes kinetic energy away and adds none. When dry friction is solved implicitly in the step,
// Plant::step holds a stopped joint in that solve instead (two-sided), and logs its held
// torque up to the friction bound as friction; this pass then runs on the result.
void Plant::apply_end_stops(const JointVectord& q0, JointVectord& q, JointVectord& v) noexcept {
  const int n = model_->dof();
  const auto& joints = model_->arm().joints;
  // On a stop: beyond it now, or resting on it at the start of the step (end_stop_contact).
  auto at_upper = [&](int i) {
    return q[i] >= joints[static_cast<size_t>(i)].upper_rad ||
           q0[i] >= joints[static_cast<size_t>(i)].upper_rad;
  };
  auto at_lower = [&](int i) {
    return q[i] <= joints[static_cast<size_t>(i)].lower_rad ||
           q0[i] <= joints[static_cast<size_t>(i)].lower_rad;
  };
  auto outwards = [&](int i, const JointVectord& vel) {
    return (at_upper(i) && vel[i] > 0.0) || (at_lower(i) && vel[i] < 0.0);
  };
  auto clamp_to_limits = [&](JointVectord& x) {
    for (int i = 0; i < n; ++i) {
      const auto& jt = joints[static_cast<size_t>(i)];
      x[i] = std::clamp(x[i], jt.lower_rad, jt.upper_rad);
    }
  };
  Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, kMaxJoints, 1> stopped(n);
  bool any = false;
  for (int i = 0; i < n; ++i) any |= stopped[i] = outwards(i, v);
  if (!any) {
    clamp_to_limits(q);  // a joint that crossed its limit within the step and turned back
    return;
  }
  if ((q - inverse_mass_q_).cwiseAbs().maxCoeff() > kInverseMassRefreshRad) {
    JointVectord acc;
    bullet_acceleration(q, v, nullptr, acc);  // Bullet's factorisation at q
    refresh_inverse_mass(q);
  }
  const JointMatrixd& a = bullet_->inverse_mass;
  const JointVectord v_free = v;
  JointVectord impulse = JointVectord::Zero(n);
  for (int round = 0; round < 2 * n; ++round) {
    std::array<int, kMaxJoints> idx{};
    int k = 0;
    for (int i = 0; i < n; ++i)
      if (stopped[i]) idx[static_cast<size_t>(k++)] = i;
    v = v_free;
    impulse.setZero();
    if (k > 0) {
      JointMatrixd a_ss(k, k);
      JointVectord rhs(k);
      for (int r = 0; r < k; ++r) {
        rhs[r] = -v_free[idx[static_cast<size_t>(r)]];
        for (int c = 0; c < k; ++c)
          a_ss(r, c) = a(idx[static_cast<size_t>(r)], idx[static_cast<size_t>(c)]);
      }
      const JointVectord p = a_ss.ldlt().solve(rhs);
      for (int c = 0; c < k; ++c) impulse[idx[static_cast<size_t>(c)]] = p[c];
      v += a * impulse;
      for (int c = 0; c < k; ++c) v[idx[static_cast<size_t>(c)]] = 0.0;  // exactly at rest
    }
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      if (stopped[i] && ((at_upper(i) && impulse[i] > 0.0) || (at_lower(i) && impulse[i] < 0.0))) {
        stopped[i] = false;  // the stop would have to pull
        changed = true;
      } else if (!stopped[i] && outwards(i, v)) {
        stopped[i] = true;
        changed = true;
      }
    }
    if (!changed) break;
  }
  for (int i = 0; i < n; ++i) {  // held on the stop it pushes against
    if (!stopped[i]) continue;
    const auto& jt = joints[static_cast<size_t>(i)];
    q[i] = at_upper(i) ? jt.upper_rad : jt.lower_rad;
  }
  clamp_to_limits(q);
}

void Plant::set_bullet_state(const JointVectord& q, const JointVectord& qd) noexcept {
  btMultiBody& body = *bullet_->body;
  for (int i = 0; i < model_->dof(); ++i) {
    body.setJointPos(i, q[i]);
    body.setJointVel(i, qd[i]);
  }
}

// Joint accelerations from Bullet's articulated-body pass at (q, qd) under gravity and the
// smooth joint torques: motor (duty held, back-EMF at qd), viscous friction, external torque
// and, when `dry_torque` is given, dry friction applied as a torque.
void Plant::bullet_acceleration(const JointVectord& q, const JointVectord& qd,
                                const JointVectord* dry_torque, JointVectord& acc) noexcept {
  const int n = model_->dof();
  const PlantModel& m = *model_;
  btMultiBody& body = *bullet_->body;
  set_bullet_state(q, qd);
  body.clearForcesAndTorques();
  const btVector3 g = bt(m.arm().gravity_m_s2);
  for (int i = 0; i < n; ++i) {
    body.addLinkForce(i, g * body.getLinkMass(i));
    const ServoModel& s = m.robot().servos[i].servo;
    double tau = external_[i];
    if (m.options().servos_enabled && torque_enabled_[i]) {
      tau += ::smc::plant::motor_torque_nm<double>(s.motor, duty_[i], s.supply_voltage_v, qd[i]);
    }
    if (m.options().friction_enabled) tau -= s.motor.friction.viscous_nm_s_per_rad * qd[i];
    if (dry_torque) tau += (*dry_torque)[i];
    body.addJointTorque(i, tau);
  }
  // With dt = 1 the velocity update of the pass is the acceleration itself.
  body.computeAccelerationsArticulatedBodyAlgorithmMultiDof(
      1.0, bullet_->scratch_r, bullet_->scratch_v, bullet_->scratch_m, false, false, false);
  acc.resize(n);
  for (int i = 0; i < n; ++i) acc[i] = body.getJointVel(i) - qd[i];
}

void Plant::step() noexcept {
  const int n = model_->dof();
  const PlantModel& m = *model_;
  const double dt = m.physics_step_s();
  const int substeps = m.options().substeps_per_tick;
  if (step_count_ % substeps == 0) firmware_tick();
  Bullet& b = *bullet_;

  // Dry friction: a joint far from rest slides against full friction for the whole step, which
  // is a constant torque; a joint that friction could stop within the step needs the implicit
  // (impulse) treatment. The test uses the inverse-mass diagonal of the last solve.
  JointVectord limit(n), dry_torque(n);
  bool implicit = false;
  const bool friction = m.options().friction_enabled;
  for (int i = 0; i < n; ++i) {
    const FrictionParams<>& f = m.robot().servos[i].servo.motor.friction;
    const double dry = friction ? dry_friction_nm(f, qd_[i]) : 0.0;
    limit[i] = dry * dt;
    dry_torque[i] = qd_[i] > 0.0 ? -dry : (qd_[i] < 0.0 ? dry : 0.0);
    const double reach = dt * (std::abs(last_acceleration_[i]) + 2.0 * b.inverse_mass(i, i) * dry);
    if (dry > 0.0 && std::abs(qd_[i]) <= 2.0 * reach) implicit = true;
  }

  // Heun (explicit trapezoid), second order, two articulated-body passes per step.
  const JointVectord q0 = q_, v0 = qd_;
  JointVectord a1, a2;
  bullet_acceleration(q0, v0, implicit ? nullptr : &dry_torque, a1);
  if (implicit && (q0 - inverse_mass_q_).cwiseAbs().maxCoeff() > kInverseMassRefreshRad) {
    refresh_inverse_mass(q0);  // from Bullet's factorisation of the pass just made
  }
  JointVectord v, q;
  if (m.options().integrator == Integrator::kHeun) {
    const JointVectord q1 = q0 + dt * v0;
    const JointVectord v1 = v0 + dt * a1;
    bullet_acceleration(q1, v1, implicit ? nullptr : &dry_torque, a2);
    v = v0 + 0.5 * dt * (a1 + a2);
    q = q0 + 0.5 * dt * (v0 + v1);
  } else {  // Bullet's own scheme: v += dt a, then q += dt v
    v = v0 + dt * a1;
    q = q0 + dt * v;
  }
  // Viscous friction as the integrator applied it (Heun: the mean of its two stages).
  const JointVectord v_viscous =
      m.options().integrator == Integrator::kHeun ? JointVectord(0.5 * (v0 + (v0 + dt * a1))) : v0;
  for (int i = 0; i < n; ++i) {
    const double viscous =
        friction ? m.robot().servos[i].servo.motor.friction.viscous_nm_s_per_rad : 0.0;
    friction_torque_[i] = -viscous * v_viscous[i] + (implicit ? 0.0 : dry_torque[i]);
  }
  if (implicit) {
    JointVectord impulse;
    Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, kMaxJoints, 1> stuck;
    // A joint driven into its end stop is held there in the same solve (an unbounded impulse
    // at rest), so that stiction elsewhere sees the stop's reaction; its friction share is
    // what its bound allows.
    JointVectord solve_limit = limit;
    std::array<double, kMaxJoints> stop_rad;  // the stop a joint is held on, NaN: none
    stop_rad.fill(std::numeric_limits<double>::quiet_NaN());
    if (m.options().end_stops) {
      const auto& joints = m.arm().joints;
      for (int i = 0; i < n; ++i) {
        const auto& jt = joints[static_cast<size_t>(i)];
        if (std::max(q[i], q0[i]) >= jt.upper_rad && v[i] > 0.0)
          stop_rad[static_cast<size_t>(i)] = jt.upper_rad;
        if (std::min(q[i], q0[i]) <= jt.lower_rad && v[i] < 0.0)
          stop_rad[static_cast<size_t>(i)] = jt.lower_rad;
        if (!std::isnan(stop_rad[static_cast<size_t>(i)]))
          solve_limit[i] = std::numeric_limits<double>::infinity();
      }
    }
    solve_dry_friction(b.inverse_mass, v, solve_limit, impulse, stuck);
    const JointVectord dv = b.inverse_mass * impulse;
    v += dv;
    // Heun: the impulse acts uniformly over the step; Euler: positions follow the new velocity.
    q += (m.options().integrator == Integrator::kHeun ? 0.5 : 1.0) * dt * dv;
    for (int i = 0; i < n; ++i) {
      friction_torque_[i] += std::clamp(impulse[i], -limit[i], limit[i]) / dt;
      if (stuck[i]) {  // held by stiction (or its end stop): exactly at rest, no creep
        v[i] = 0.0;
        q[i] =
            std::isnan(stop_rad[static_cast<size_t>(i)]) ? q0[i] : stop_rad[static_cast<size_t>(i)];
      }
    }
  }
  if (m.options().end_stops) apply_end_stops(q0, q, v);
  for (int i = 0; i < n; ++i) {
    const ServoModel& s = m.robot().servos[i].servo;
    motor_torque_[i] =
        (m.options().servos_enabled && torque_enabled_[i])
            ? ::smc::plant::motor_torque_nm<double>(s.motor, duty_[i], s.supply_voltage_v, v0[i])
            : 0.0;
  }
  last_acceleration_ = (v - v0) / dt;
  q_ = q;
  qd_ = v;
  ++step_count_;
  time_s_ = static_cast<double>(step_count_) * dt;
  if (step_count_ % substeps == 0) record_sample();
}

void Plant::advance_to(double time_s) noexcept {
  const double dt = model_->physics_step_s();
  while (time_s_ + 0.5 * dt < time_s) step();
}

JointVectord Plant::bullet_accelerations(const JointVectord& q, const JointVectord& qd,
                                         const JointVectord& tau) {
  const int n = model_->dof();
  btMultiBody& body = *bullet_->body;
  set_bullet_state(q, qd);
  body.clearForcesAndTorques();
  const btVector3 g = bt(model_->arm().gravity_m_s2);
  for (int i = 0; i < n; ++i) {
    body.addLinkForce(i, g * body.getLinkMass(i));
    body.addJointTorque(i, tau[i]);
  }
  body.computeAccelerationsArticulatedBodyAlgorithmMultiDof(
      1.0, bullet_->scratch_r, bullet_->scratch_v, bullet_->scratch_m, false, false, false);
  JointVectord acc(n);
  for (int i = 0; i < n; ++i) acc[i] = body.getJointVel(i) - qd[i];
  set_bullet_state(q_, qd_);
  body.clearForcesAndTorques();
  return acc;
}

}  // namespace smc::plant
