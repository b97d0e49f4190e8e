// The whole-arm output-error fit (smc/identify/whole_arm.h): one residual block per log, the
// arm's free rollout (arm_rollout.h) differentiated by Jets through the whole log (arm_cost.h).
#include "smc/identify/whole_arm.h"

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <Eigen/Sparse>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <thread>

#include "arm_cost.h"
#include "arm_rollout.h"
#include "fit_log_common.h"
#include "leverage_adjusted_score.h"
#include "smc/common/error.h"

namespace smc::identify {
namespace {

using detail::ArmFitLog;
using detail::ArmRolloutSetup;
using detail::kArmServoParams;

using detail::kMaxWholeArmJoints;

ArmRolloutSetup make_setup(const plant::RobotDescription& robot, const WholeArmOptions& o) {
  ArmRolloutSetup s;
  for (const plant::JointServo& js : robot.servos) s.servos.push_back(js.servo);
  s.arm = robot.arm;
  for (plant::ArmJoint& j : s.arm.joints) j.armature_kg_m2 = 0.0;  // a parameter now
  if (robot.payload) {
    s.payload_joint = robot.payload->joint_index;
    s.payload_inertia_kg_m2 = robot.payload->inertia.inertia_kg_m2;
  }
  s.firmware_period_s = o.firmware_period_s;
  using Ticks = WholeArmOptions::TickModel;
  s.quantize = o.ticks != Ticks::kNone;
  s.encoder = o.ticks == Ticks::kStaircase ? ArmRolloutSetup::Encoder::kStaircase
                                           : ArmRolloutSetup::Encoder::kContinuous;
  return s;
}

ArmFitLog make_arm_log(const plant::ServoLog& log, const std::string& source,
                       const plant::RobotDescription& robot) {
  ArmFitLog a;
  a.name = source;
  const int n = robot.arm.dof();
  for (int j = 0; j < n; ++j) {
    const std::string& name = robot.arm.joints[static_cast<size_t>(j)].name;
    if (std::find(log.joint_names.begin(), log.joint_names.end(), name) == log.joint_names.end()) {
      throw InputError(source, "q." + name,
                       fmt::format("the arm's joint '{}' is not in the log (a whole-arm fit "
                                   "needs every joint's columns)",
                                   name));
    }
    const FitLog f = detail::fit_log_common(
        log, source, name, robot.servos[static_cast<size_t>(j)].servo.supply_voltage_v);
    if (j == 0) {
      a.period_s = f.period_s;
      a.samples = static_cast<int>(f.position_rad.size());
    }
    a.goal_rad.insert(a.goal_rad.end(), f.goal_rad.begin(), f.goal_rad.end());
    a.position_rad.insert(a.position_rad.end(), f.position_rad.begin(), f.position_rad.end());
    a.supply_v.insert(a.supply_v.end(), f.supply_v.begin(), f.supply_v.end());
    a.torque_on.insert(a.torque_on.end(), f.torque_on.begin(), f.torque_on.end());
    a.velocity0_rad_s.push_back(f.velocity0_rad_s);
    a.kp.push_back(f.kp);
  }
  return a;
}

std::vector<double> servo_start(const plant::RobotDescription& robot) {
  std::vector<double> p;
  for (const plant::JointServo& js : robot.servos) {
    const std::vector<double> s = detail::arm_servo_parameters(js.servo);
    p.insert(p.end(), s.begin(), s.end());
  }
  return p;
}

std::vector<double> rms_per_joint(const std::vector<double>& q, const ArmFitLog& log, int n) {
  std::vector<double> out(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    double sum = 0.0;
    for (int k = 0; k < log.samples; ++k) {
      const double e = q[static_cast<size_t>(j * log.samples + k)] - log.position(j, k);
      sum += e * e;
    }
    out[static_cast<size_t>(j)] = std::sqrt(sum / log.samples);
  }
  return out;
}

std::vector<double> rollout_double(const ArmRolloutSetup& setup, const ArmFitLog& log,
                                   const std::vector<double>& servo,
                                   const std::array<double, 4>& payload, double read_delay_s,
                                   const std::vector<double>& q0, double reading_noise_rad,
                                   const std::vector<double>& position_offset_rad) {
  const int n = setup.arm.dof();
  std::vector<const double*> blocks;
  for (int j = 0; j < n; ++j) blocks.push_back(servo.data() + kArmServoParams * j);
  std::vector<double> q(static_cast<size_t>(n * log.samples));
  detail::rollout_arm<double>(setup, log, blocks, payload.data(), read_delay_s, q0.data(), q.data(),
                              &reading_noise_rad, position_offset_rad.data());
  return q;
}

// Whether anything in the arm's dynamics depends on joint j's angle: the mass matrix and the
// gravity torque at each log's first posture, and at it with joint j turned by 0.3 rad. Not for
// a first joint whose axis is vertical (the whole arm turns about it: no inertia or gravity
// term changes), whose encoder offset the logs then cannot inform.
std::vector<bool> angle_informs_dynamics(const ArmRolloutSetup& setup,
                                         const std::vector<ArmFitLog>& logs,
                                         const std::vector<double>& servo,
                                         const std::array<double, 4>& payload) {
  const int n = setup.arm.dof();
  plant::InertialParams<double> inertial;
  inertial.armature_kg_m2.resize(n);
  for (int j = 0; j < n; ++j)
    inertial.armature_kg_m2[j] =
        servo[static_cast<size_t>(kArmServoParams * j + detail::kArmArmature)];
  if (setup.payload_joint >= 0) {
    inertial.payload_joint = setup.payload_joint;
    inertial.payload_mass_kg = payload[0];
    inertial.payload_com_m = {payload[1], payload[2], payload[3]};
    inertial.payload_inertia_kg_m2 = setup.payload_inertia_kg_m2;
  }
  std::vector<bool> informs(static_cast<size_t>(n), false);
  const plant::JointVectord still = plant::JointVectord::Zero(n);
  for (const ArmFitLog& log : logs) {
    plant::JointVectord q(n);
    for (int j = 0; j < n; ++j) q[j] = log.position(j, 0);
    const plant::JointMatrixd m0 = plant::mass_matrix<double>(setup.arm, q, &inertial);
    const plant::JointVectord g0 = plant::bias_torque<double>(setup.arm, q, still, &inertial);
    const double scale = m0.cwiseAbs().maxCoeff() + g0.cwiseAbs().maxCoeff();
    for (int j = 0; j < n; ++j) {
      plant::JointVectord turned = q;
      turned[j] += 0.3;
      const double change =
          (plant::mass_matrix<double>(setup.arm, turned, &inertial) - m0).cwiseAbs().maxCoeff() +
          (plant::bias_torque<double>(setup.arm, turned, still, &inertial) - g0)
              .cwiseAbs()
              .maxCoeff();
      if (change > 1e-9 * scale) informs[static_cast<size_t>(j)] = true;
    }
  }
  return informs;
}

void check_arm(const plant::RobotDescription& robot) {
  if (robot.arm.dof() > kMaxWholeArmJoints) {
    throw InputError(robot.source, "joints",
                     fmt::format("{} joints: the whole-arm fit handles up to {}", robot.arm.dof(),
                                 kMaxWholeArmJoints));
  }
}

// The delta method's partial derivatives of k_t = β/α and R = β/α² in α and β: {∂k_t/∂α,
// ∂k_t/∂β, ∂R/∂α, ∂R/∂β}. The deviations below and the parameters' correlations
// (fit_whole_arm) take them.
std::array<double, 4> torque_constant_resistance_partials(double a, double b) {
  return {-b / (a * a), 1.0 / a, -2.0 * b / (a * a * a), 1.0 / (a * a)};
}

// The delta method's Jacobian T from the fit's columns of interest (per joint α, β, J_a, τ_c,
// τ_s − τ_c, b; the rest as they are) to the reported ones (k_t, R, J_a, τ_c, τ_s, b): C' =
// T C Tᵀ. `alpha_beta`: each joint's α and β.
Eigen::MatrixXd reported_transform(int p, const std::vector<std::array<double, 2>>& alpha_beta) {
  Eigen::MatrixXd t = Eigen::MatrixXd::Identity(p, p);
  for (size_t j = 0; j < alpha_beta.size(); ++j) {
    const int c = (kArmServoParams - 1) * static_cast<int>(j);  // α, β, J_a, τ_c, τ_s − τ_c, b
    const auto d = torque_constant_resistance_partials(alpha_beta[j][0], alpha_beta[j][1]);
    t(c, c) = d[0];  // k_t = β/α
    t(c, c + 1) = d[1];
    t(c + 1, c) = d[2];  // R = β/α²
    t(c + 1, c + 1) = d[3];
    t(c + 4, c + 3) = 1.0;  // τ_s = τ_c + (τ_s − τ_c)
  }
  return t;
}

// The reported names of a joint's six servo columns (suffixes of its name) and of the payload's.
constexpr std::array<const char*, 6> kServoFields = {
    ".torque_constant_nm_per_a", ".resistance_ohm", ".armature_kg_m2", ".coulomb_nm", ".static_nm",
    ".viscous_nm_s_per_rad"};
constexpr std::array<const char*, 4> kPayloadFields = {"payload.mass_kg", "payload.com_x_m",
                                                       "payload.com_y_m", "payload.com_z_m"};

// √(da² σ_α² + db² σ_β² + 2 da db cov(α, β)).
double delta_method_stddev(const WholeArmServo& s, double da, double db) {
  const double sa = s.stddev[detail::kArmAlpha], sb = s.stddev[detail::kArmBeta];
  return std::sqrt(std::max(
      0.0, da * da * sa * sa + db * db * sb * sb + 2.0 * da * db * s.alpha_beta_covariance));
}

}  // namespace

double WholeArmServo::torque_constant_stddev() const {
  const auto d = torque_constant_resistance_partials(alpha_nm_per_v, beta_nm_s_per_rad);
  return delta_method_stddev(*this, d[0], d[1]);
}

double WholeArmServo::resistance_stddev() const {
  const auto d = torque_constant_resistance_partials(alpha_nm_per_v, beta_nm_s_per_rad);
  return delta_method_stddev(*this, d[2], d[3]);
}

double WholeArmServo::static_stddev() const {
  const double sc = stddev[detail::kArmCoulomb], se = stddev[detail::kArmStaticExcess];
  return std::sqrt(std::max(0.0, sc * sc + se * se + 2.0 * coulomb_static_excess_covariance));
}

double WholeArmServo::alpha_beta_correlation() const {
  const double d = stddev[detail::kArmAlpha] * stddev[detail::kArmBeta];
  return d > 0.0 ? std::clamp(alpha_beta_covariance / d, -1.0, 1.0) : 0.0;
}

namespace {

// One parameter of interest as WholeArmFit reports it.
struct NamedEstimate {
  std::string name;
  double value = 0.0, stddev = 0.0;
};

// WholeArmFit's parameters of interest in WholeArmFit::parameter_names' order, with their
// reported values and deviations. The order is WholeArmProblem::interest()'s, the servos'
// α, β and τ_s − τ_c given as k_t, R and τ_s.
std::vector<NamedEstimate> named_estimates(const WholeArmFit& fit) {
  std::vector<NamedEstimate> e;
  for (const WholeArmServo& s : fit.servos) {
    const auto field = [&](size_t k) { return s.joint + kServoFields[k]; };
    e.push_back({field(0), s.torque_constant_nm_per_a(), s.torque_constant_stddev()});
    e.push_back({field(1), s.resistance_ohm(), s.resistance_stddev()});
    e.push_back({field(2), s.armature_kg_m2, s.stddev[detail::kArmArmature]});
    e.push_back({field(3), s.coulomb_nm, s.stddev[detail::kArmCoulomb]});
    // On its bound (no excess) τ_s is τ_c, with no deviation of its own: as the identification
    // file writes it.
    e.push_back({field(4), s.coulomb_nm + s.static_excess_nm,
                 s.static_excess_nm <= 1e-12 ? 0.0 : s.static_stddev()});
    e.push_back({field(5), s.viscous_nm_s_per_rad, s.stddev[detail::kArmViscous]});
  }
  if (fit.payload_fitted) {
    e.push_back({kPayloadFields[0], fit.payload_mass_kg, fit.payload_mass_stddev_kg});
    for (size_t k = 0; k < 3; ++k)
      e.push_back({kPayloadFields[k + 1], fit.payload_com_m[k], fit.payload_com_stddev_m[k]});
  }
  e.push_back({"read_delay_s", fit.read_delay_s, fit.read_delay_stddev_s});
  if (fit.reading_noise_fitted)
    e.push_back({"reading_noise_rad", fit.reading_noise_rad, fit.reading_noise_stddev_rad});
  for (const WholeArmServo& s : fit.servos) {
    if (s.position_offset_fitted) {
      e.push_back(
          {s.joint + ".position_offset_rad", s.position_offset_rad, s.position_offset_stddev_rad});
    }
  }
  return e;
}

// Gaussian priors on entries of one parameter block: residual i is w_i (x[c_i] − x0_i).
class PriorCost final : public ceres::CostFunction {
 public:
  PriorCost(int block_size, std::vector<int> column, std::vector<double> centre,
            std::vector<double> weight)
      : block_size_(block_size),
        column_(std::move(column)),
        centre_(std::move(centre)),
        weight_(std::move(weight)) {
    set_num_residuals(static_cast<int>(column_.size()));
    mutable_parameter_block_sizes()->push_back(block_size);
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    for (size_t i = 0; i < column_.size(); ++i) {
      residuals[i] = weight_[i] * (x[0][column_[i]] - centre_[i]);
    }
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      std::fill(jacobians[0], jacobians[0] + column_.size() * static_cast<size_t>(block_size_),
                0.0);
      for (size_t i = 0; i < column_.size(); ++i) {
        jacobians[0][i * static_cast<size_t>(block_size_) + static_cast<size_t>(column_[i])] =
            weight_[i];
      }
    }
    return true;
  }

 private:
  int block_size_;
  std::vector<int> column_;
  std::vector<double> centre_, weight_;
};

// The fit's Ceres problem over its own parameter storage (never moved once the residual
// blocks point into it): every servo's parameters, the payload's, the read delay and each
// log's initial positions, with their bounds.
struct WholeArmProblem {
  int n = 0;
  ArmRolloutSetup setup;
  std::vector<ArmFitLog> logs;
  std::vector<double> servo;
  std::array<double, 4> payload{};
  double read_delay = 0.0;
  std::vector<std::vector<double>> q0;
  double reading_noise = 0.0;   // [rad]; ≤ 0: continuous readings
  std::vector<double> offsets;  // the encoders' position offsets [rad] (n)
  bool fit_payload = false;
  bool fit_reading_noise = false;
  // WholeArmOptions::fit_position_offsets: the joints whose offset is free (those whose angle
  // the dynamics depend on); none free: the block is constant.
  std::vector<bool> offset_free;
  bool fit_offsets = false;
  std::unique_ptr<ceres::Problem> problem;

  // The residual blocks point into the members: never copied or moved.
  WholeArmProblem(const WholeArmProblem&) = delete;
  WholeArmProblem& operator=(const WholeArmProblem&) = delete;
  WholeArmProblem(const plant::RobotDescription& robot, const std::vector<plant::ServoLog>& in,
                  const std::vector<std::string>& sources, const WholeArmOptions& o) {
    check_arm(robot);
    if (in.empty()) throw InputError("--logs", "", "no training log");
    if (sources.size() != in.size())
      throw std::invalid_argument("fit_whole_arm: one source name per log expected");
    if (!(o.initial_position_bound_rad > 0.0) || !(o.max_read_delay_s > 0.0) ||
        !(o.initial_read_delay_s >= 0.0 && o.initial_read_delay_s <= o.max_read_delay_s) ||
        !(o.firmware_period_s > 0.0) || o.max_iterations < 1 || o.num_threads < 1 ||
        !(o.prior_relative_spread >= 0.0) || !std::isfinite(o.prior_relative_spread) ||
        !(o.prior_noise_rad > 0.0) || !std::isfinite(o.prior_noise_rad) ||
        !(o.reading_noise_rad >= 0.0) || !std::isfinite(o.reading_noise_rad) ||
        !(o.deviation_window_s > 0.0) || !std::isfinite(o.deviation_window_s) ||
        !(o.function_tolerance > 0.0 && o.function_tolerance < 1.0) ||
        o.simulated_deviation_replicas < 0 || o.simulated_deviation_replicas == 1) {
      throw std::invalid_argument(
          "fit_whole_arm: options expect a position bound > 0, 0 <= initial read delay <= its "
          "maximum, a firmware period > 0, iterations and threads >= 1, a prior spread >= 0, "
          "a prior noise > 0, a reading noise >= 0, a deviation window > 0, a function "
          "tolerance in (0, 1) and 0 or at least 2 simulated-deviation replicas");
    }
    n = robot.arm.dof();
    setup = make_setup(robot, o);
    for (size_t i = 0; i < in.size(); ++i) logs.push_back(make_arm_log(in[i], sources[i], robot));
    servo = servo_start(robot);
    const bool has_payload = robot.payload.has_value();
    if (has_payload) {
      const Eigen::Vector3d c = robot.payload->inertia.com_m;
      payload = {robot.payload->inertia.mass_kg, c.x(), c.y(), c.z()};
    }
    fit_payload = has_payload && o.fit_payload;
    read_delay = o.initial_read_delay_s;
    fit_reading_noise = o.fit_reading_noise;
    // The coarsest joint's tick bounds a fitted noise (rollout_arm floors it per joint).
    double tick = 0.0;
    for (const plant::ServoModel& s : setup.servos) tick = std::max(tick, s.rad_per_tick());
    reading_noise = o.reading_noise_rad;
    if (fit_reading_noise && !(reading_noise > 0.0)) reading_noise = 0.25 * tick;
    offsets.assign(static_cast<size_t>(n), 0.0);
    offset_free.assign(static_cast<size_t>(n), false);
    if (o.fit_position_offsets) offset_free = angle_informs_dynamics(setup, logs, servo, payload);
    fit_offsets = std::find(offset_free.begin(), offset_free.end(), true) != offset_free.end();
    q0.resize(logs.size());
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    for (size_t i = 0; i < logs.size(); ++i) {
      const ArmFitLog& a = logs[i];
      for (int j = 0; j < n; ++j) q0[i].push_back(a.position(j, 0));
      data_blocks.push_back(problem->AddResidualBlock(
          detail::make_arm_cost(n, setup, a), nullptr, servo.data(), payload.data(), &read_delay,
          q0[i].data(), &reading_noise, offsets.data()));
      for (int j = 0; j < n; ++j) {
        problem->SetParameterLowerBound(q0[i].data(), j,
                                        a.position(j, 0) - o.initial_position_bound_rad);
        problem->SetParameterUpperBound(q0[i].data(), j,
                                        a.position(j, 0) + o.initial_position_bound_rad);
      }
    }
    // Physical bounds; the Stribeck velocity is held at the robot file's (the logs hardly
    // constrain the width of the dip, and a free one trades against the static excess).
    std::vector<int> held;
    for (int j = 0; j < n; ++j) {
      problem->SetParameterLowerBound(servo.data(), kArmServoParams * j + detail::kArmAlpha, 1e-4);
      problem->SetParameterLowerBound(servo.data(), kArmServoParams * j + detail::kArmBeta, 1e-6);
      for (int k : {detail::kArmArmature, detail::kArmCoulomb, detail::kArmStaticExcess,
                    detail::kArmViscous}) {
        problem->SetParameterLowerBound(servo.data(), kArmServoParams * j + k, 0.0);
      }
      held.push_back(kArmServoParams * j + detail::kArmStribeckV);
    }
    problem->SetManifold(servo.data(), new ceres::SubsetManifold(kArmServoParams * n, held));
    if (fit_payload) {
      problem->SetParameterLowerBound(payload.data(), detail::kPayloadMass, 0.0);
      for (int k = 1; k < 4; ++k) {
        problem->SetParameterLowerBound(payload.data(), k, payload[static_cast<size_t>(k)] - 0.5);
        problem->SetParameterUpperBound(payload.data(), k, payload[static_cast<size_t>(k)] + 0.5);
      }
    } else {
      problem->SetParameterBlockConstant(payload.data());
    }
    problem->SetParameterLowerBound(&read_delay, 0, 0.0);
    problem->SetParameterUpperBound(&read_delay, 0, o.max_read_delay_s);
    if (fit_reading_noise) {
      reading_noise = std::clamp(reading_noise, detail::kMinReadingNoiseTicks * tick, tick);
      problem->SetParameterLowerBound(&reading_noise, 0, detail::kMinReadingNoiseTicks * tick);
      problem->SetParameterUpperBound(&reading_noise, 0, tick);
    } else {
      problem->SetParameterBlockConstant(&reading_noise);
    }
    if (fit_offsets) {
      std::vector<int> held_offsets;
      for (int j = 0; j < n; ++j) {
        problem->SetParameterLowerBound(offsets.data(), j, -kMaxPositionOffsetRad);
        problem->SetParameterUpperBound(offsets.data(), j, kMaxPositionOffsetRad);
        if (!offset_free[static_cast<size_t>(j)]) held_offsets.push_back(j);
      }
      if (!held_offsets.empty())
        problem->SetManifold(offsets.data(), new ceres::SubsetManifold(n, held_offsets));
    } else {
      problem->SetParameterBlockConstant(offsets.data());
    }
    if (o.prior_relative_spread > 0.0) add_priors(o.prior_relative_spread, o.prior_noise_rad);
  }
  // A fitted encoder offset stays within this [rad] (about 11°: a horn a spline tooth off).
  static constexpr double kMaxPositionOffsetRad = 0.2;

  // The logs' residual blocks (the priors' follow them).
  std::vector<ceres::ResidualBlockId> data_blocks;
  std::vector<ceres::ResidualBlockId> prior_blocks;

  // Priors on the robot file's values (WholeArmOptions::prior_relative_spread).
  void add_priors(double spread, double noise_rad) {
    std::vector<int> column;
    std::vector<double> centre, weight;
    for (int c = 0; c < kArmServoParams * n; ++c) {
      if (c % kArmServoParams == detail::kArmStribeckV) continue;
      const double v = servo[static_cast<size_t>(c)];
      if (!(std::abs(v) > 0.0)) continue;  // no scale to state a spread in
      column.push_back(c);
      centre.push_back(v);
      weight.push_back(noise_rad / (spread * std::abs(v)));
    }
    prior_blocks.push_back(problem->AddResidualBlock(
        new PriorCost(kArmServoParams * n, column, centre, weight), nullptr, servo.data()));
    if (fit_payload) {
      column.clear();
      centre.clear();
      weight.clear();
      const double com_scale =
          std::sqrt(payload[1] * payload[1] + payload[2] * payload[2] + payload[3] * payload[3]);
      for (int k = 0; k < 4; ++k) {
        const double scale = k == 0 ? std::abs(payload[0]) : com_scale;
        if (!(scale > 0.0)) continue;
        column.push_back(k);
        centre.push_back(payload[static_cast<size_t>(k)]);
        weight.push_back(noise_rad / (spread * scale));
      }
      if (!column.empty()) {
        prior_blocks.push_back(problem->AddResidualBlock(new PriorCost(4, column, centre, weight),
                                                         nullptr, payload.data()));
      }
    }
  }

  size_t residuals() const {
    size_t r = 0;
    for (const ArmFitLog& a : logs) r += static_cast<size_t>(n * a.samples);
    return r;
  }

  // The parameters of interest in the tangent space's column order: every servo's six free
  // ones, the payload's four (when fitted), the read delay, the reading noise (when fitted),
  // the free encoder offsets (when fitted); the initial positions follow.
  std::vector<double*> interest() {
    std::vector<double*> c;
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < kArmServoParams; ++k) {
        if (k != detail::kArmStribeckV)
          c.push_back(&servo[static_cast<size_t>(kArmServoParams * j + k)]);
      }
    }
    if (fit_payload) {
      for (int k = 0; k < 4; ++k) c.push_back(&payload[static_cast<size_t>(k)]);
    }
    c.push_back(&read_delay);
    if (fit_reading_noise) c.push_back(&reading_noise);
    if (fit_offsets) {
      for (int j = 0; j < n; ++j) {
        if (offset_free[static_cast<size_t>(j)]) c.push_back(&offsets[static_cast<size_t>(j)]);
      }
    }
    return c;
  }

  // Gauss–Newton information JᵀJ at the current values (one Jacobian evaluation) over every
  // free parameter, interest() first, the priors' included; `cost` gets the logs' ½ Σ r² (the
  // priors' residuals left out).
  Eigen::MatrixXd information(int threads, double& cost) {
    Eigen::MatrixXd prior;
    Eigen::MatrixXd info = information(threads, cost, prior);
    return info + prior;
  }
  // The logs' information and, apart, the priors' (zero without priors). With `score`, also
  // the middle of a cluster-robust sandwich from the same evaluation: the logs' score Σ Jᵢᵀ rᵢ
  // taken in windows of `window` samples of every joint of a log, each window's adjusted for
  // its leverage (LeverageAdjustedScore, CR2) against the information plus the priors', and
  // the outer products summed. It keeps what varies from sample to sample, as the readings'
  // rounding does, and what is correlated within a window.
  // With `gradient`, also the gradient Jᵀr of the whole cost (the logs' and the priors').
  Eigen::MatrixXd information(int threads, double& cost, Eigen::MatrixXd& prior,
                              Eigen::MatrixXd* score = nullptr, int window = 1,
                              std::vector<double>* gradient = nullptr) {
    prior.resize(0, 0);
    std::vector<double> prior_gradient;
    if (!prior_blocks.empty()) {
      double prior_cost = 0.0;
      prior = information_of(prior_blocks, 1, prior_cost, nullptr, 1, nullptr,
                             gradient != nullptr ? &prior_gradient : nullptr);
    }
    Eigen::MatrixXd info =
        information_of(data_blocks, threads, cost, score, window, &prior, gradient);
    if (prior.size() == 0) prior = Eigen::MatrixXd::Zero(info.rows(), info.cols());
    if (gradient != nullptr) {
      for (size_t c = 0; c < prior_gradient.size() && c < gradient->size(); ++c)
        (*gradient)[c] += prior_gradient[c];
    }
    return info;
  }

  ceres::Problem::EvaluateOptions evaluate_options(
      const std::vector<ceres::ResidualBlockId>& blocks, int threads) {
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = blocks;
    eo.parameter_blocks.push_back(servo.data());
    if (fit_payload) eo.parameter_blocks.push_back(payload.data());
    eo.parameter_blocks.push_back(&read_delay);
    if (fit_reading_noise) eo.parameter_blocks.push_back(&reading_noise);
    if (fit_offsets) eo.parameter_blocks.push_back(offsets.data());
    for (auto& q : q0) eo.parameter_blocks.push_back(q.data());
    eo.num_threads = threads;
    return eo;
  }

  // JᵀJ of `blocks` (`jacobian`, when given, gets J); with `score` (data blocks only: their rows
  // are each log's n × samples residuals, joint-major) the sandwich's middle of information() as
  // well, its leverages against JᵀJ plus `prior` (when not empty).
  Eigen::MatrixXd information_of(const std::vector<ceres::ResidualBlockId>& blocks, int threads,
                                 double& cost, Eigen::MatrixXd* score = nullptr, int window = 1,
                                 const Eigen::MatrixXd* prior = nullptr,
                                 std::vector<double>* gradient = nullptr,
                                 ceres::CRSMatrix* jacobian = nullptr) {
    ceres::Problem::EvaluateOptions eo = evaluate_options(blocks, threads);
    ceres::CRSMatrix jac;
    std::vector<double> res;
    if (!problem->Evaluate(eo, &cost, score != nullptr ? &res : nullptr, gradient, &jac))
      throw std::runtime_error("whole-arm fit: the Jacobian could not be evaluated");
    // The rows' outer products added into the upper triangle of `m`.
    const auto add_rows = [&jac](Eigen::MatrixXd& m, int first, int last) {
      for (int r = first; r < last; ++r) {
        for (int x = jac.rows[r]; x < jac.rows[r + 1]; ++x) {
          for (int y = x; y < jac.rows[r + 1]; ++y) {
            const int cx = jac.cols[x], cy = jac.cols[y];
            m(std::min(cx, cy), std::max(cx, cy)) += jac.values[x] * jac.values[y];
          }
        }
      }
    };
    Eigen::MatrixXd upper = Eigen::MatrixXd::Zero(jac.num_cols, jac.num_cols);
    add_rows(upper, 0, jac.num_rows);
    const Eigen::MatrixXd info = upper.selfadjointView<Eigen::Upper>();
    if (score != nullptr) {
      LeverageAdjustedScore adjusted(prior != nullptr && prior->size() > 0 ? info + *prior : info);
      Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(jac.num_cols, jac.num_cols);
      Eigen::MatrixXd window_upper(jac.num_cols, jac.num_cols);
      Eigen::VectorXd g(jac.num_cols);
      int first_row = 0;
      for (const ArmFitLog& a : logs) {
        for (int w0 = 0; w0 < a.samples; w0 += window) {
          const int w1 = std::min(a.samples, w0 + window);
          g.setZero();
          window_upper.setZero();
          for (int j = 0; j < n; ++j) {
            const int r0 = first_row + j * a.samples;
            add_rows(window_upper, r0 + w0, r0 + w1);
            for (int r = r0 + w0; r < r0 + w1; ++r) {
              for (int x = jac.rows[r]; x < jac.rows[r + 1]; ++x)
                g[jac.cols[x]] += jac.values[x] * res[static_cast<size_t>(r)];
            }
          }
          const Eigen::MatrixXd window_info = window_upper.selfadjointView<Eigen::Upper>();
          meat.selfadjointView<Eigen::Upper>().rankUpdate(adjusted.adjust(window_info, g));
        }
        first_row += n * a.samples;
      }
      *score = meat.selfadjointView<Eigen::Upper>();
    }
    if (jacobian != nullptr) *jacobian = std::move(jac);
    return info;
  }
};

// The covariance inflation Σ n / Σ (n / τ) of residual series, τ each series' integrated
// autocorrelation time (WholeArmFit::covariance_inflation; at least 1): add() takes one log's
// a − b, joints × samples, joint-major, and returns its sum of squares.
struct ResidualInflation {
  double samples = 0.0, independent = 0.0;
  double add(const double* a, const double* b, int joints, int samples_per_joint) {
    const size_t m = static_cast<size_t>(samples_per_joint);
    std::vector<double> r(m);
    double squares = 0.0;
    for (size_t j = 0; j < static_cast<size_t>(joints); ++j) {
      for (size_t k = 0; k < m; ++k) {
        r[k] = a[j * m + k] - b[j * m + k];
        squares += r[k] * r[k];
      }
      samples += static_cast<double>(m);
      independent += static_cast<double>(m) / integrated_autocorrelation_samples(r);
    }
    return squares;
  }
  double inflation() const {
    return independent > 0.0 ? std::max(1.0, samples / independent) : 1.0;
  }
};

// The score's covariance for WholeArmOptions::simulated_deviation_replicas: `replicas`
// replicas of every training log made by the rollout at the current values with `noise_rad` in
// its firmware's encoder (detail::FirmwareNoise), the score Jᵀ(ŷ − y_replica) of each at the
// current values (J the logs' Jacobian there, one evaluation; ŷ, the same for every replica,
// cancels in the covariance and is not computed), and its sample covariance. `information`
// gets that Jacobian's JᵀJ. Replica r's log i draws its noise from seed·1000003 + 1000 r + i,
// whatever the threads. `expected` (one per log, joints × samples as the rollout writes them)
// is what the fit compares the logs with at the solution; `residual_rms_rad` gets the replicas'
// RMS difference from it, what the residuals would be if the noise were all the logs held, and
// `inflation` each replica's covariance inflation of that difference (Σ n / Σ (n / τ) over the
// logs and joints, as WholeArmFit::covariance_inflation is taken of the residuals).
// Throws std::runtime_error if the Jacobian cannot be evaluated or a replica is not finite (a
// rollout that diverged).
Eigen::MatrixXd simulated_score_covariance(WholeArmProblem& wp, int threads, int replicas,
                                           std::uint64_t seed, double noise_rad,
                                           const std::vector<std::vector<double>>& expected,
                                           Eigen::MatrixXd& information, double& residual_rms_rad,
                                           std::vector<double>& inflation) {
  ceres::CRSMatrix crs;
  double cost = 0.0;
  information =
      wp.information_of(wp.data_blocks, threads, cost, nullptr, 1, nullptr, nullptr, &crs);
  const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor>> jac(
      crs.num_rows, crs.num_cols, static_cast<Eigen::Index>(crs.values.size()), crs.rows.data(),
      crs.cols.data(), crs.values.data());
  const int n = wp.n;
  std::vector<const double*> blocks;
  for (int j = 0; j < n; ++j) blocks.push_back(wp.servo.data() + kArmServoParams * j);
  Eigen::MatrixXd scores(crs.num_cols, replicas);
  std::vector<double> squares(static_cast<size_t>(replicas), 0.0);  // Σ (y_replica − expected)²
  inflation.assign(static_cast<size_t>(replicas), 1.0);
  const auto replica_score = [&](int r) {
    Eigen::VectorXd y(crs.num_rows);  // every log's replica, in the Jacobian's row order
    Eigen::Index first_row = 0;
    for (size_t i = 0; i < wp.logs.size(); ++i) {
      const ArmFitLog& a = wp.logs[i];
      detail::FirmwareNoise noise;
      noise.stddev_rad = noise_rad;
      noise.rng.seed(seed * 1000003ULL + 1000ULL * static_cast<std::uint64_t>(r) + i);
      detail::rollout_arm<double>(wp.setup, a, blocks, wp.payload.data(), wp.read_delay,
                                  wp.q0[i].data(), y.data() + first_row, nullptr, wp.offsets.data(),
                                  &noise);
      first_row += n * a.samples;
    }
    if (!y.allFinite()) {
      throw std::runtime_error(
          fmt::format("simulated deviations: replica {} diverged (a reading not finite)", r + 1));
    }
    first_row = 0;
    ResidualInflation sums;
    double sum = 0.0;
    for (size_t i = 0; i < expected.size(); ++i) {
      sum += sums.add(y.data() + first_row, expected[i].data(), n, wp.logs[i].samples);
      first_row += static_cast<Eigen::Index>(expected[i].size());
    }
    squares[static_cast<size_t>(r)] = sum;
    inflation[static_cast<size_t>(r)] = sums.inflation();
    scores.col(r) = -(jac.transpose() * y);
  };
  const int workers = std::clamp(threads, 1, replicas);
  std::vector<std::exception_ptr> errors(static_cast<size_t>(workers));
  const auto work = [&](int w) {
    try {
      for (int r = w; r < replicas; r += workers) replica_score(r);
    } catch (...) {
      errors[static_cast<size_t>(w)] = std::current_exception();
    }
  };
  {
    std::vector<std::jthread> pool;  // joined however this block is left
    for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
    work(0);
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  double total = 0.0;
  for (const double q : squares) total += q;
  residual_rms_rad = std::sqrt(total / (static_cast<double>(replicas) * crs.num_rows));
  const Eigen::MatrixXd centred = scores.colwise() - scores.rowwise().mean();
  return centred * centred.transpose() / static_cast<double>(replicas - 1);
}

// The simulated deviations are kept while the residuals' RMS is at most kSimulatedResidualRatioMax
// times the replicas' and their covariance inflation at most kSimulatedInflationRatioMax times
// the replicas' mean (WholeArmFit::simulated_deviations_declined; docs/identify.md, "When the
// replicas are declined": where the model holds, 0.91-0.98 and 0.84-0.94).
constexpr double kSimulatedResidualRatioMax = 1.5;
constexpr double kSimulatedInflationRatioMax = 1.2;

// Pseudo-inverse of a symmetric positive semi-definite matrix by eigen-decomposition, the
// eigenvalues below 1e-12 of the largest (directions nothing informs) left out; `rank` (when
// given) counts the others.
Eigen::MatrixXd pseudo_inverse(const Eigen::MatrixXd& m, int* rank = nullptr) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);
  const Eigen::VectorXd lambda = eig.eigenvalues();
  const double lmax = lambda.maxCoeff();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(lambda.size());
  int kept = 0;
  for (Eigen::Index i = 0; i < lambda.size(); ++i) {
    if (lambda[i] > 1e-12 * lmax) {
      inv[i] = 1.0 / lambda[i];
      ++kept;
    }
  }
  if (rank != nullptr) *rank = kept;
  return eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
}

// The information of the parameters of interest (the first p of `info`) with the others
// marginalised (Schur complement), relative to the values `scale` (columns scaled by them).
Eigen::MatrixXd relative_marginal_information(const Eigen::MatrixXd& info, int p,
                                              const Eigen::VectorXd& scale) {
  const int m = static_cast<int>(info.rows()) - p;
  Eigen::MatrixXd a = info.topLeftCorner(p, p);
  if (m > 0) {
    const Eigen::MatrixXd b = info.topRightCorner(p, m);
    const Eigen::MatrixXd d = info.bottomRightCorner(m, m);
    a -= b * d.completeOrthogonalDecomposition().pseudoInverse() * b.transpose();
  }
  return scale.asDiagonal() * a * scale.asDiagonal();
}

// Whether the logs ask for encoder offsets that a fit without them held at 0 (WholeArmFit::
// offset_hints): the offsets of the joints whose angle the dynamics depend on are freed at the
// solution, and one Gauss–Newton step in them, every other parameter re-optimised to first
// order, is Δδ = −S⁻¹ (g_δ − I_δθ I_θθ⁺ g_θ) (S the Schur complement of the information in the
// offsets, g the gradient Jᵀr, the priors' included), its covariance as the fit's deviations
// are taken (the leverage-adjusted sandwich with whole-tick readings, else σ² S⁻¹).
// A joint whose step is beyond three of its deviations and at least one tick is a hint. One
// Jacobian evaluation more. The problem is left with the offsets free (it is not solved again).
std::vector<WholeArmOffsetHint> offset_score_test(WholeArmProblem& wp, int threads, double sigma2,
                                                  bool sandwich, int window) {
  const std::vector<bool> informs = angle_informs_dynamics(wp.setup, wp.logs, wp.servo, wp.payload);
  std::vector<int> held, free;
  for (int j = 0; j < wp.n; ++j) (informs[static_cast<size_t>(j)] ? free : held).push_back(j);
  if (free.empty()) return {};
  const int before = static_cast<int>(wp.interest().size());  // the offsets' first column
  wp.problem->SetParameterBlockVariable(wp.offsets.data());
  if (!held.empty())
    wp.problem->SetManifold(wp.offsets.data(), new ceres::SubsetManifold(wp.n, held));
  wp.offset_free = informs;
  wp.fit_offsets = true;
  double cost = 0.0;
  Eigen::MatrixXd prior, score;
  std::vector<double> gradient;
  const Eigen::MatrixXd info =
      wp.information(threads, cost, prior, sandwich ? &score : nullptr, window, &gradient) + prior;
  const int k = static_cast<int>(free.size()), m = static_cast<int>(info.rows());
  // The step is −S⁻¹ L g with L = [−I_δθ I_θθ⁺, 1] (the offsets' rows, every column).
  std::vector<int> others;  // every column but the offsets'
  for (int c = 0; c < m; ++c)
    if (c < before || c >= before + k) others.push_back(c);
  const Eigen::Index t = static_cast<Eigen::Index>(others.size());
  Eigen::MatrixXd i_tt(t, t), i_dt(k, t);
  for (Eigen::Index a = 0; a < t; ++a) {
    for (Eigen::Index b = 0; b < t; ++b)
      i_tt(a, b) = info(others[static_cast<size_t>(a)], others[static_cast<size_t>(b)]);
    for (int d = 0; d < k; ++d) i_dt(d, a) = info(before + d, others[static_cast<size_t>(a)]);
  }
  const Eigen::MatrixXd i_tt_inv = pseudo_inverse(i_tt);
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(k, m);
  const Eigen::MatrixXd lt = -i_dt * i_tt_inv;
  for (Eigen::Index a = 0; a < t; ++a) l.col(others[static_cast<size_t>(a)]) = lt.col(a);
  for (int d = 0; d < k; ++d) l(d, before + d) = 1.0;
  const Eigen::MatrixXd schur_inv = pseudo_inverse(l * info * l.transpose());
  const Eigen::VectorXd g = Eigen::Map<const Eigen::VectorXd>(gradient.data(), m);
  const Eigen::VectorXd step = -schur_inv * (l * g);
  // Its covariance as the fit's deviations are taken: the sandwich's with whole-tick readings,
  // S⁻¹ L B Lᵀ S⁻¹ (B the score's covariance over the fit's windows), else σ² S⁻¹.
  const Eigen::MatrixXd cov =
      sandwich ? Eigen::MatrixXd(schur_inv * l * score * l.transpose() * schur_inv)
               : Eigen::MatrixXd(sigma2 * schur_inv);
  std::vector<WholeArmOffsetHint> hints;
  for (int d = 0; d < k; ++d) {
    const int j = free[static_cast<size_t>(d)];
    const double sd = std::sqrt(std::max(0.0, cov(d, d)));
    const double tick = wp.setup.servos[static_cast<size_t>(j)].rad_per_tick();
    if (std::abs(step[d]) > 3.0 * sd && std::abs(step[d]) >= tick) {
      hints.push_back({j, step[d], sd});
    }
  }
  return hints;
}

Eigen::VectorXd value_scale(const std::vector<double*>& params) {
  Eigen::VectorXd s(static_cast<Eigen::Index>(params.size()));
  for (size_t c = 0; c < params.size(); ++c) {
    s[static_cast<Eigen::Index>(c)] = std::max(std::abs(*params[c]), 1e-9);
  }
  return s;
}

}  // namespace

const char* tick_model_name(WholeArmOptions::TickModel t) {
  switch (t) {
    case WholeArmOptions::TickModel::kStaircase:
      return "staircase";
    case WholeArmOptions::TickModel::kGoals:
      return "goals";
    case WholeArmOptions::TickModel::kNone:
      return "none";
  }
  return "?";
}

WholeArmOptions::TickModel parse_tick_model(const std::string& name) {
  for (auto t : {WholeArmOptions::TickModel::kStaircase, WholeArmOptions::TickModel::kGoals,
                 WholeArmOptions::TickModel::kNone}) {
    if (name == tick_model_name(t)) return t;
  }
  throw std::invalid_argument("'" + name + "', expected staircase, goals or none");
}

namespace {
constexpr const char* kReadingNoiseExpected = ": expected a noise in 0..0.1 [rad] or 'fit'";
bool reading_noise_in_range(double x) {
  return x >= 0.0 && x <= 0.1;
}  // NaN not
}  // namespace

void set_reading_noise(WholeArmOptions& o, double value_rad) {
  if (!reading_noise_in_range(value_rad)) {
    throw std::invalid_argument(fmt::format("{}", value_rad) + kReadingNoiseExpected);
  }
  o.fit_reading_noise = false;
  o.reading_noise_rad = value_rad;
}

void set_reading_noise(WholeArmOptions& o, const std::string& value) {
  if (value == "fit") {
    o.fit_reading_noise = true;
    return;
  }
  char* end = nullptr;
  const double x = std::strtod(value.c_str(), &end);
  // The text as given in the message, not the number it parsed to.
  if (value.empty() || end != value.c_str() + value.size() || !reading_noise_in_range(x)) {
    throw std::invalid_argument("'" + value + "'" + kReadingNoiseExpected);
  }
  set_reading_noise(o, x);
}

WholeArmFit fit_whole_arm(const plant::RobotDescription& robot,
                          const std::vector<plant::ServoLog>& logs,
                          const std::vector<std::string>& sources, const WholeArmOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  WholeArmProblem wp(robot, logs, sources, o);
  const int n = wp.n;
  std::vector<double>& servo = wp.servo;
  std::array<double, 4>& payload = wp.payload;
  double& read_delay = wp.read_delay;

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.num_threads = o.num_threads;
  so.logging_type = ceres::SILENT;
  // With bounds, Ceres follows every trust-region step with a projected line search whose
  // gradient costs one more Jacobian (a full Jet rollout of every log) at the candidate, then
  // evaluates the Jacobian there again once the step is accepted: half the fit's time, for a
  // search its authors call "not terribly effective" (ceres-solver issue 187). Without it the
  // steps are still projected onto the bounds (ParameterBlock::Plus clamps).
  so.max_num_line_search_step_size_iterations = 0;
  ceres::Solver::Summary summary;
  ceres::Solve(so, wp.problem.get(), &summary);
  if (!summary.IsSolutionUsable()) {
    throw std::runtime_error("whole-arm fit: Ceres found no usable solution: " +
                             summary.BriefReport());
  }

  WholeArmFit fit;
  fit.iterations = static_cast<int>(summary.iterations.size());
  fit.final_cost = summary.final_cost;
  fit.ceres_report = summary.BriefReport();
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.read_delay_s = read_delay;
  fit.payload_fitted = wp.fit_payload;
  fit.position_offsets_fitted = wp.fit_offsets;
  fit.payload_mass_kg = payload[0];
  fit.payload_com_m = {payload[1], payload[2], payload[3]};
  fit.prior_relative_spread = o.prior_relative_spread;
  fit.prior_noise_rad = o.prior_relative_spread > 0.0 ? o.prior_noise_rad : 0.0;
  fit.ticks = o.ticks;
  fit.reading_noise_rad = wp.reading_noise;
  fit.reading_noise_fitted = wp.fit_reading_noise;
  if (wp.fit_reading_noise) {
    const double lower = wp.problem->GetParameterLowerBound(&wp.reading_noise, 0),
                 upper = wp.problem->GetParameterUpperBound(&wp.reading_noise, 0);
    if (wp.reading_noise <= lower * (1.0 + 1e-6)) fit.reading_noise_at_bound = "lower";
    if (wp.reading_noise >= upper * (1.0 - 1e-6)) fit.reading_noise_at_bound = "upper";
  }

  // Deviations and identifiability from the Gauss–Newton information JᵀJ at the solution (one
  // more Jacobian evaluation). The initial positions are nuisance parameters: the covariance
  // of the others is the inverse's block, which accounts for them.
  const size_t residuals = wp.residuals();
  double cost = 0.0;
  Eigen::MatrixXd prior_info, score;  // score: with the readings in whole ticks (below)
  const bool sandwich = wp.reading_noise > 0.0;
  const int window =
      std::max(1, static_cast<int>(std::lround(o.deviation_window_s / wp.logs[0].period_s)));
  const Eigen::MatrixXd data_info =
      wp.information(o.num_threads, cost, prior_info, sandwich ? &score : nullptr, window);
  fit.final_cost = cost;  // the logs' alone
  const int cols = static_cast<int>(data_info.rows());
  const std::vector<double*> column_param = wp.interest();
  const int p_interest = static_cast<int>(column_param.size());
  // Output-error residuals are correlated over many samples (model error, not sensor noise):
  // as the one-joint fit (ServoFitResult::covariance_inflation), the white-residual covariance
  // is scaled by Σ n / Σ (n / τ), τ the integrated autocorrelation time of each log's and
  // joint's residual series at the solution.
  std::vector<std::vector<double>> train_q;
  {
    ResidualInflation sums;
    for (size_t i = 0; i < wp.logs.size(); ++i) {
      const ArmFitLog& a = wp.logs[i];
      train_q.push_back(rollout_double(wp.setup, a, servo, payload, read_delay, wp.q0[i],
                                       wp.reading_noise, wp.offsets));
      sums.add(train_q.back().data(), a.position_rad.data(), n, a.samples);
    }
    fit.covariance_inflation = sums.inflation();
  }
  const double sigma2 = fit.covariance_inflation * 2.0 * cost /
                        std::max<double>(1.0, static_cast<double>(residuals) - cols);
  fit.residual_rms_rad =
      std::sqrt(2.0 * cost / std::max<double>(1.0, static_cast<double>(residuals)));
  // The precision: the logs' information over their (inflated) residual variance, plus the
  // priors' over the variance they were weighed with (σ_n² (p − p₀)²/σ_p²: their own 1/σ_p²),
  // so that along a direction only a prior informs, the deviation is the prior's.
  const double prior_noise2 = o.prior_noise_rad * o.prior_noise_rad;
  const Eigen::MatrixXd precision = data_info / sigma2 + prior_info / prior_noise2;
  // The directions the logs do not inform (precision below 1e-12 of the largest) are reported
  // through the rank.
  fit.information_columns = cols;
  Eigen::MatrixXd cov_all = pseudo_inverse(precision, &fit.information_rank);
  if (sandwich) {
    // Readings compared with their expected value in whole ticks: the error's variance is not
    // one σ² but large where the reading is about to change tick (where the rollout's reading
    // is steep, its Jacobian large) and small between, so σ² (JᵀJ)⁻¹ understated the spread
    // over noise seeds 1.1 to 3.4 times (6 seeds, 0.1 mrad). The sandwich H⁻¹ S H⁻¹ instead,
    // H = JᵀJ plus the priors' (their residuals σ_n (p − p₀)/σ_p in the same units), S the
    // logs' score covariance over windows of deviation_window_s (WholeArmProblem::information),
    // each window's score adjusted for its leverage (CR2), plus the priors' as
    // pseudo-observations of noise σ_n (so that where only a prior informs, its σ_p comes out),
    // the directions H does not inform left out as above. Where few windows inform a direction
    // the fit follows their errors and the raw sandwich understates; the adjustment raises the
    // deviations 8 to 26% on the validations (docs/identify.md, "The leverage adjustment").
    const Eigen::MatrixXd bread = pseudo_inverse(data_info + prior_info);
    cov_all = bread * (score + prior_info * prior_noise2) * bread;
    fit.deviation_window_s = window * wp.logs[0].period_s;
  }
  std::optional<double> reading_noise_variance;  // the residuals', kept by the simulated ones
  if (o.simulated_deviation_replicas > 0) {
    // The score's covariance from replicas made with the noise in the firmware
    // (WholeArmOptions::simulated_deviation_replicas), H and J taken with the readings
    // continuous: the expected reading at a fraction of a tick of noise is steep where the
    // reading is about to change tick and flat between, and its local slopes overstate what
    // the logs tell. Chosen on known truth, not derived: with the readings' own slopes the
    // deviations came out 0.73 of the noise seeds' spread on cool3 with coasts, with
    // continuous ones 1.03 (docs/identify.md, "Simulated deviations").
    const double noise = wp.reading_noise > 0.0 ? wp.reading_noise : fit.residual_rms_rad;
    const double reading_noise = wp.reading_noise;
    // The continuous readings do not inform their noise: its deviation stays the residuals'.
    double residuals_reading_noise_variance = 0.0;
    if (wp.fit_reading_noise) {
      const auto c = std::find(column_param.begin(), column_param.end(), &wp.reading_noise);
      residuals_reading_noise_variance =
          cov_all(c - column_param.begin(), c - column_param.begin());
    }
    wp.reading_noise = 0.0;  // restored below, on a throw too
    Eigen::MatrixXd continuous_info, simulated;
    std::vector<double> replica_inflation;
    try {
      simulated = simulated_score_covariance(
          wp, o.num_threads, o.simulated_deviation_replicas, o.simulated_deviation_seed, noise,
          train_q, continuous_info, fit.simulated_residual_rms_rad, replica_inflation);
      fit.simulated_covariance_inflation =
          std::accumulate(replica_inflation.begin(), replica_inflation.end(), 0.0) /
          static_cast<double>(replica_inflation.size());
    } catch (const std::runtime_error& e) {  // a replica diverged: the fit itself stands
      fit.simulated_declined_because = e.what();
    }
    wp.reading_noise = reading_noise;
    // The replicas hold the noise and nothing the model gets wrong. Residuals well beyond
    // theirs, or correlated over more samples than theirs, are model error (on the real XL330
    // pendulum 61.6 mrad against their 0.75, an inflation of 85 against their 4.6): there the
    // replicas' deviations would count none of it (k_t ± 0.0000 where the sandwich gives
    // ± 0.0095), and the sandwich's, which count the residuals, are kept. (With continuous
    // readings the replicas' noise is the residuals' RMS, so only the inflation can decline.)
    if (fit.simulated_declined_because.empty() &&
        !(fit.residual_rms_rad <= kSimulatedResidualRatioMax * fit.simulated_residual_rms_rad)) {
      fit.simulated_declined_because = fmt::format(
          "the residuals' RMS, {:.3g} mrad, is {:.3g} times the replicas' {:.3g} (more than {})",
          1e3 * fit.residual_rms_rad, fit.residual_rms_rad / fit.simulated_residual_rms_rad,
          1e3 * fit.simulated_residual_rms_rad, kSimulatedResidualRatioMax);
    }
    if (fit.simulated_declined_because.empty() &&
        !(fit.covariance_inflation <=
          kSimulatedInflationRatioMax * fit.simulated_covariance_inflation)) {
      fit.simulated_declined_because = fmt::format(
          "the residuals' covariance inflation, {:.3g}, is {:.3g} times the replicas' {:.3g} "
          "(more than {}): they are correlated over more samples than noise makes them",
          fit.covariance_inflation, fit.covariance_inflation / fit.simulated_covariance_inflation,
          fit.simulated_covariance_inflation, kSimulatedInflationRatioMax);
    }
    if (fit.simulated_declined_because.empty()) {
      // The priors' information does not depend on the readings: the sandwich's is taken.
      const Eigen::MatrixXd bread = pseudo_inverse(continuous_info + prior_info);
      cov_all = bread * (simulated + prior_info * prior_noise2) * bread;
      fit.deviation_window_s = 0.0;
      fit.simulated_deviation_replicas = o.simulated_deviation_replicas;
      if (wp.fit_reading_noise) reading_noise_variance = residuals_reading_noise_variance;
    }
  }
  std::map<const double*, int> column_of;
  for (int c = 0; c < p_interest; ++c) column_of[column_param[static_cast<size_t>(c)]] = c;
  const auto cov = [&](const double* x, const double* y) {
    return cov_all(column_of.at(x), column_of.at(y));
  };
  {
    // √(largest / smallest eigenvalue) of the relative marginal information.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ce(
        relative_marginal_information(precision, p_interest, value_scale(column_param)));
    const double largest = ce.eigenvalues().maxCoeff(), smallest = ce.eigenvalues().minCoeff();
    fit.relative_condition_number =
        smallest > 0.0 ? std::sqrt(largest / smallest) : std::numeric_limits<double>::infinity();
  }
  for (int j = 0; j < n; ++j) {
    const double* p = servo.data() + kArmServoParams * j;
    WholeArmServo s;
    s.joint = robot.arm.joints[static_cast<size_t>(j)].name;
    s.alpha_nm_per_v = p[detail::kArmAlpha];
    s.beta_nm_s_per_rad = p[detail::kArmBeta];
    s.armature_kg_m2 = p[detail::kArmArmature];
    s.coulomb_nm = p[detail::kArmCoulomb];
    s.static_excess_nm = p[detail::kArmStaticExcess];
    s.stribeck_velocity_rad_s = p[detail::kArmStribeckV];
    s.viscous_nm_s_per_rad = p[detail::kArmViscous];
    for (int k = 0; k < kArmServoParams; ++k) {
      s.stddev[static_cast<size_t>(k)] = k == detail::kArmStribeckV
                                             ? std::numeric_limits<double>::quiet_NaN()
                                             : std::sqrt(std::max(0.0, cov(p + k, p + k)));
    }
    const double* a = p + detail::kArmAlpha;
    const double* be = p + detail::kArmBeta;
    const double* c = p + detail::kArmCoulomb;
    const double* e = p + detail::kArmStaticExcess;
    s.alpha_beta_covariance = cov(a, be);
    s.coulomb_static_excess_covariance = cov(c, e);
    const double* off = &wp.offsets[static_cast<size_t>(j)];
    s.position_offset_rad = *off;
    s.position_offset_fitted = wp.offset_free[static_cast<size_t>(j)];
    s.position_offset_stddev_rad =
        s.position_offset_fitted ? std::sqrt(std::max(0.0, cov(off, off))) : 0.0;
    fit.servos.push_back(s);
  }
  if (fit.payload_fitted) {
    fit.payload_mass_stddev_kg = std::sqrt(std::max(0.0, cov(&payload[0], &payload[0])));
    for (int k = 0; k < 3; ++k) {
      const double* x = &payload[static_cast<size_t>(k + 1)];
      fit.payload_com_stddev_m[static_cast<size_t>(k)] = std::sqrt(std::max(0.0, cov(x, x)));
    }
  }
  fit.read_delay_stddev_s = std::sqrt(std::max(0.0, cov(&read_delay, &read_delay)));
  if (wp.fit_reading_noise) {
    fit.reading_noise_stddev_rad = std::sqrt(
        std::max(0.0, reading_noise_variance.value_or(cov(&wp.reading_noise, &wp.reading_noise))));
  }
  for (size_t i = 0; i < wp.logs.size(); ++i) {
    fit.train_rms_rad.push_back(rms_per_joint(train_q[i], wp.logs[i], n));
  }
  {
    // The parameters by name, their linearised correlation in k_t, R and τ_s (the delta
    // method's Jacobian T from α, β, τ_c, τ_s − τ_c: C' = T C Tᵀ), and each one's bound.
    const std::vector<NamedEstimate> named = named_estimates(fit);
    if (static_cast<int>(named.size()) != p_interest)
      throw std::logic_error("whole-arm fit: the parameters' names do not match their columns");
    std::vector<std::array<double, 2>> alpha_beta;
    for (const WholeArmServo& s : fit.servos)
      alpha_beta.push_back({s.alpha_nm_per_v, s.beta_nm_s_per_rad});
    const Eigen::MatrixXd t = reported_transform(p_interest, alpha_beta);
    const Eigen::MatrixXd c = t * cov_all.topLeftCorner(p_interest, p_interest) * t.transpose();
    fit.parameter_correlation = Eigen::MatrixXd::Zero(p_interest, p_interest);
    for (int a = 0; a < p_interest; ++a) {
      for (int b = 0; b < p_interest; ++b) {
        const double d = std::sqrt(std::max(0.0, c(a, a)) * std::max(0.0, c(b, b)));
        fit.parameter_correlation(a, b) = d > 0.0 ? std::clamp(c(a, b) / d, -1.0, 1.0) : 0.0;
      }
    }
    const double com_distance =
        std::sqrt(payload[1] * payload[1] + payload[2] * payload[2] + payload[3] * payload[3]);
    for (const NamedEstimate& e : named) {
      fit.parameter_names.push_back(e.name);
      double bound = kWeakRelativeDeviation * std::abs(e.value);
      if (e.name.rfind("payload.com_", 0) == 0) bound = kWeakRelativeDeviation * com_distance;
      if (e.name == "read_delay_s" || e.name == "reading_noise_rad") bound = 0.0;
      fit.weak_deviation_bound.push_back(bound);
    }
    for (int j = 0; j < n; ++j) {  // an offset: one tick of its encoder
      const std::string name = fit.servos[static_cast<size_t>(j)].joint + ".position_offset_rad";
      for (size_t k = 0; k < fit.parameter_names.size(); ++k) {
        if (fit.parameter_names[k] == name)
          fit.weak_deviation_bound[k] = robot.servos[static_cast<size_t>(j)].servo.rad_per_tick();
      }
    }
  }
  if (!o.fit_position_offsets && o.offset_score_test)
    fit.offset_hints = offset_score_test(wp, o.num_threads, sigma2, sandwich, window);
  fit.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fit;
}

std::vector<WholeArmWeakParameter> weak_parameters(const WholeArmFit& fit) {
  const std::vector<NamedEstimate> named = named_estimates(fit);
  const size_t p = fit.parameter_names.size();
  std::vector<WholeArmWeakParameter> weak;
  if (named.size() != p || fit.weak_deviation_bound.size() != p ||
      fit.parameter_correlation.rows() != static_cast<Eigen::Index>(p)) {
    return weak;  // a fit made without them (a replica's estimates)
  }
  for (size_t i = 0; i < p; ++i) {
    const double bound = fit.weak_deviation_bound[i];
    if (!(bound > 0.0) || !(named[i].stddev > bound)) continue;
    WholeArmWeakParameter w;
    w.name = named[i].name;
    w.value = named[i].value;
    w.stddev = named[i].stddev;
    w.relative = named[i].stddev / bound;
    for (size_t k = 0; k < p; ++k) {
      const double rho =
          fit.parameter_correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k));
      if (k != i && std::abs(rho) >= 0.5 && std::abs(rho) > std::abs(w.correlation)) {
        w.partner = named[k].name;
        w.correlation = rho;
      }
    }
    weak.push_back(w);
  }
  std::stable_sort(weak.begin(), weak.end(),
                   [](const WholeArmWeakParameter& a, const WholeArmWeakParameter& b) {
                     return a.relative > b.relative;
                   });
  return weak;
}

namespace {

// An exact null direction (β and b with the torque on) comes out at 1e-18..1e-20 of the largest
// eigenvalue, a weak one (an encoder offset against the payload's centre of mass on a short
// log) at 1e-12: only the first are cut, the second counts with its large deviation.
constexpr double kUninformedEigenvalue = 1e-14, kUninformedComponent = 1e-3;

// WholeArmInformation's names, values and deviations per rad of noise for `wp`'s parameters of
// interest at their current values, from `info` (JᵀJ over every free parameter, interest()
// first). The covariance is taken relative (each column scaled by its value; the centre of
// mass's by its distance from the joint and an encoder offset's by one tick, as the
// weak-parameter bounds take them), so that its
// pseudo-inverse is well scaled, then α, β → k_t, R and τ_c, τ_s − τ_c → τ_s as the fit's
// correlation is (T C Tᵀ).
void predict_deviations(WholeArmProblem& wp, const Eigen::MatrixXd& marginal,
                        WholeArmInformation& out) {
  const std::vector<double*> interest = wp.interest();
  const int p = static_cast<int>(interest.size());
  const double com_distance =
      std::sqrt(wp.payload[1] * wp.payload[1] + wp.payload[2] * wp.payload[2] +
                wp.payload[3] * wp.payload[3]);
  Eigen::VectorXd scale = value_scale(interest);
  // A servo parameter at 0 (τ_s − τ_c on its bound, no Coulomb or viscous friction) by its
  // joint's friction (the viscous by its back-EMF damping), so that it is not mistaken for an
  // uninformed direction; its relative deviation is then taken against that scale too.
  constexpr double kZero = 1e-9;
  for (int j = 0; j < wp.n; ++j) {
    const double* v = wp.servo.data() + kArmServoParams * j;
    const int c = (kArmServoParams - 1) * j;
    const double friction =
        std::max({std::abs(v[detail::kArmCoulomb]), std::abs(v[detail::kArmStaticExcess]), 1e-3});
    if (std::abs(v[detail::kArmCoulomb]) < kZero) scale[c + 3] = friction;
    if (std::abs(v[detail::kArmStaticExcess]) < kZero) scale[c + 4] = friction;
    if (std::abs(v[detail::kArmViscous]) < kZero)
      scale[c + 5] = std::max(std::abs(v[detail::kArmBeta]), 1e-3);
  }
  for (int k = 1; k < 4 && wp.fit_payload; ++k) {
    const int c = (kArmServoParams - 1) * wp.n + k;
    scale[c] = com_distance > 1e-6 ? com_distance : 0.01;  // at the joint: by 1 cm
  }
  // An encoder offset (0 at the robot file's values) by one tick of its encoder.
  for (int j = 0,
           c = p - static_cast<int>(std::count(wp.offset_free.begin(), wp.offset_free.end(), true));
       j < wp.n && wp.fit_offsets; ++j) {
    if (wp.offset_free[static_cast<size_t>(j)])
      scale[c++] = wp.setup.servos[static_cast<size_t>(j)].rad_per_tick();
  }
  // A direction the logs do not inform (an eigenvalue below kUninformedEigenvalue of the
  // largest: β and b with the torque on throughout) leaves every parameter it involves without
  // a deviation (infinite), rather than the pseudo-inverse's silence about it.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scale.asDiagonal() * marginal *
                                                           scale.asDiagonal());
  const double largest = eig.eigenvalues().maxCoeff();
  Eigen::MatrixXd rel = Eigen::MatrixXd::Zero(p, p);
  std::vector<bool> uninformed(static_cast<size_t>(p), false);
  for (Eigen::Index k = 0; k < p; ++k) {
    const double l = eig.eigenvalues()[k];
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    if (l > kUninformedEigenvalue * largest) {
      rel += v * v.transpose() / l;
      continue;
    }
    for (int i = 0; i < p; ++i) {
      if (std::abs(v[i]) > kUninformedComponent) uninformed[static_cast<size_t>(i)] = true;
    }
  }
  const Eigen::MatrixXd cov = scale.asDiagonal() * rel * scale.asDiagonal();
  std::vector<std::array<double, 2>> alpha_beta;
  for (int j = 0; j < wp.n; ++j) {
    const double* s = wp.servo.data() + kArmServoParams * j;
    alpha_beta.push_back({s[detail::kArmAlpha], s[detail::kArmBeta]});
    const std::string& name = wp.setup.arm.joints[static_cast<size_t>(j)].name;
    const double kt = s[detail::kArmBeta] / s[detail::kArmAlpha];
    for (const char* f : kServoFields) out.names.push_back(name + f);
    out.values.insert(
        out.values.end(),
        {kt, kt / s[detail::kArmAlpha], s[detail::kArmArmature], s[detail::kArmCoulomb],
         s[detail::kArmCoulomb] + s[detail::kArmStaticExcess], s[detail::kArmViscous]});
  }
  if (wp.fit_payload) {
    out.names.insert(out.names.end(), kPayloadFields.begin(), kPayloadFields.end());
    out.values.insert(out.values.end(), wp.payload.begin(), wp.payload.end());
  }
  out.names.push_back("read_delay_s");
  out.values.push_back(wp.read_delay);
  if (wp.fit_reading_noise) {
    out.names.push_back("reading_noise_rad");
    out.values.push_back(wp.reading_noise);
  }
  for (int j = 0; j < wp.n && wp.fit_offsets; ++j) {
    if (!wp.offset_free[static_cast<size_t>(j)]) continue;
    out.names.push_back(wp.setup.arm.joints[static_cast<size_t>(j)].name + ".position_offset_rad");
    out.values.push_back(wp.offsets[static_cast<size_t>(j)]);
  }
  if (static_cast<int>(out.names.size()) != p)
    throw std::logic_error(
        "whole_arm_information: the parameters' names do not match their columns");
  const Eigen::MatrixXd t = reported_transform(p, alpha_beta);
  const Eigen::MatrixXd c = t * cov * t.transpose();
  for (int i = 0; i < p; ++i) {
    bool none = false;  // through T: k_t and R from α and β, τ_s from τ_c and τ_s − τ_c
    for (int k = 0; k < p; ++k)
      none = none || (t(i, k) != 0.0 && uninformed[static_cast<size_t>(k)]);
    const double d =
        none ? std::numeric_limits<double>::infinity() : std::sqrt(std::max(0.0, c(i, i)));
    out.deviation_per_rad.push_back(d);
    const bool target =
        i < (kArmServoParams - 1) * wp.n || (wp.fit_payload && i == (kArmServoParams - 1) * wp.n);
    // Relative to the value, or for one at 0 to the scale its column took (above; τ_s is
    // never 0 where τ_c is not).
    const double value = std::abs(out.values[static_cast<size_t>(i)]);
    const double r = d / (value > kZero ? value : scale[i]);
    if (target && none) ++out.uninformed_parameters;
    if (target && !none && r > out.worst_relative_deviation_per_rad) {
      out.worst_relative_deviation_per_rad = r;
      out.worst_parameter = out.names[static_cast<size_t>(i)];
    }
  }
}

}  // namespace

WholeArmInformation whole_arm_information(const plant::RobotDescription& robot,
                                          const std::vector<plant::ServoLog>& logs,
                                          const std::vector<std::string>& sources,
                                          const WholeArmOptions& options,
                                          const WholeArmInformation* with) {
  WholeArmOptions o = options;
  o.fit_reading_noise = false;  // not a design's concern (whole_arm.h)
  if (with != nullptr && o.prior_relative_spread > 0.0)
    throw std::invalid_argument("whole_arm_information: `with` and priors would count them twice");
  WholeArmProblem wp(robot, logs, sources, o);
  double cost = 0.0;
  const Eigen::MatrixXd info = wp.information(options.num_threads, cost);
  const std::vector<double*> interest = wp.interest();
  const int p = static_cast<int>(interest.size());
  Eigen::MatrixXd marginal = relative_marginal_information(info, p, Eigen::VectorXd::Ones(p));
  if (with != nullptr) {
    if (with->marginal_information.rows() != p || with->marginal_information.cols() != p)
      throw std::invalid_argument("whole_arm_information: `with` is of other parameters");
    marginal += with->marginal_information;
  }
  const Eigen::VectorXd scale = value_scale(interest);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scale.asDiagonal() * marginal *
                                                           scale.asDiagonal());
  WholeArmInformation out;
  out.parameters = static_cast<int>(interest.size());
  const double largest = eig.eigenvalues().maxCoeff();
  out.log_det = 0.0;
  // Eigenvalues floored at 1e-12 of the largest: a direction the logs do not inform counts
  // as that floor, whatever rounding left in it.
  for (Eigen::Index i = 0; i < eig.eigenvalues().size(); ++i) {
    const double l = eig.eigenvalues()[i];
    out.log_det += std::log(std::max(l, 1e-12 * largest));
    if (l > 1e-12 * largest) ++out.rank;
  }
  const double smallest = eig.eigenvalues().minCoeff();
  out.condition_number =
      smallest > 0.0 ? std::sqrt(largest / smallest) : std::numeric_limits<double>::infinity();
  predict_deviations(wp, marginal, out);
  if (with != nullptr && with->names != out.names)
    throw std::invalid_argument("whole_arm_information: `with` is of other parameters");
  out.marginal_information = std::move(marginal);
  return out;
}

WholeArmTrace whole_arm_trace(const WholeArmFit& fit, const plant::RobotDescription& robot,
                              const plant::ServoLog& log, const std::string& source,
                              const WholeArmOptions& options) {
  check_arm(robot);
  const int n = robot.arm.dof();
  if (static_cast<int>(fit.servos.size()) != n)
    throw std::invalid_argument("whole_arm_trace: the fit is for another number of joints");
  // The fit's tick and reading models, whatever `options` say (the reading noise below).
  WholeArmOptions as_fitted = options;
  as_fitted.ticks = fit.ticks;
  const ArmRolloutSetup setup = make_setup(robot, as_fitted);
  const ArmFitLog a = make_arm_log(log, source, robot);
  std::vector<double> servo;
  for (const WholeArmServo& s : fit.servos) {
    servo.insert(servo.end(),
                 {s.alpha_nm_per_v, s.beta_nm_s_per_rad, s.armature_kg_m2, s.coulomb_nm,
                  s.static_excess_nm, s.stribeck_velocity_rad_s, s.viscous_nm_s_per_rad});
  }
  const std::array<double, 4> payload = {fit.payload_mass_kg, fit.payload_com_m[0],
                                         fit.payload_com_m[1], fit.payload_com_m[2]};
  std::vector<double> q0, offsets;
  for (int j = 0; j < n; ++j) q0.push_back(a.position(j, 0));
  for (const WholeArmServo& s : fit.servos) offsets.push_back(s.position_offset_rad);
  const std::vector<double> q = rollout_double(setup, a, servo, payload, fit.read_delay_s, q0,
                                               fit.reading_noise_rad, offsets);
  WholeArmTrace t;
  t.name = source;
  t.period_s = a.period_s;
  for (int j = 0; j < n; ++j) {
    t.joints.push_back(robot.arm.joints[static_cast<size_t>(j)].name);
    const auto row = [&](const std::vector<double>& v) {
      const auto b = v.begin() + static_cast<std::ptrdiff_t>(j) * a.samples;
      return std::vector<double>(b, b + a.samples);
    };
    t.goal_rad.push_back(row(a.goal_rad));
    t.measured_rad.push_back(row(a.position_rad));
    t.model_rad.push_back(row(q));
    t.kp.push_back(a.kp[static_cast<size_t>(j)]);
    t.vin_v.push_back(a.supply_v[static_cast<size_t>(j) * a.samples]);
    // The one-joint fit's scores (MAE, RMS, residual whiteness) of this joint's rollout.
    FitLog joint_log;
    joint_log.name = source;
    joint_log.position_rad = t.measured_rad.back();
    joint_log.torque_on = row(a.torque_on);
    const LogScore sc = score_rollout(t.model_rad.back(), joint_log, ServoModelKind::kStribeck);
    t.mae_rad.push_back(sc.mae_rad);
    t.rms_rad.push_back(sc.rms_rad);
    t.lag1_autocorrelation.push_back(sc.lag1_autocorrelation);
  }
  return t;
}

std::vector<double> whole_arm_rms_rad(const WholeArmFit& fit, const plant::RobotDescription& robot,
                                      const plant::ServoLog& log, const std::string& source,
                                      const WholeArmOptions& options) {
  return whole_arm_trace(fit, robot, log, source, options).rms_rad;
}

std::string format_whole_arm_trace(const WholeArmTrace& t) {
  std::string out = fmt::format(
      "# whole-arm fit trace of {}: goal, measured and the fitted arm's "
      "free rollout per joint [rad]\nt",
      t.name);
  for (const std::string& j : t.joints) out += fmt::format(",goal.{0},q.{0},model.{0}", j);
  out += "\n";
  const size_t samples = t.goal_rad.empty() ? 0 : t.goal_rad[0].size();
  for (size_t k = 0; k < samples; ++k) {
    out += fmt::format("{:.6f}", static_cast<double>(k) * t.period_s);
    for (size_t j = 0; j < t.joints.size(); ++j) {
      out += fmt::format(",{:.9g},{:.9g},{:.9g}", t.goal_rad[j][k], t.measured_rad[j][k],
                         t.model_rad[j][k]);
    }
    out += "\n";
  }
  return out;
}

}  // namespace smc::identify
