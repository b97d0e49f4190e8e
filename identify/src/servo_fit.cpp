// The output-error fit (SPEC §5): Ceres over the rollouts of rollout.h, covariance, scores.
#include "smc/identify/servo_fit.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "residuals.h"
#include "rollout.h"
#include "smc/common/error.h"

namespace smc::identify {

using namespace detail;

void ServoFitOptions::validate() const {
  auto bad = [](const char* f, double v, const char* e) {
    throw std::invalid_argument(fmt::format("ServoFitOptions.{} = {}, expected {}", f, v, e));
  };
  if (!(firmware_period_s > 0.0 && firmware_period_s <= 0.01))
    bad("firmware_period_s", firmware_period_s, "0..0.01 s");
  if (!(p_divisor > 0.0)) bad("p_divisor", p_divisor, "> 0");
  if (ticks_per_turn <= 0) bad("ticks_per_turn", ticks_per_turn, "> 0");
  if (!(pwm_limit_raw > 0.0 && pwm_limit_raw <= 885.0))
    bad("pwm_limit_raw", pwm_limit_raw, "0..885");
  if (max_iterations < 1) bad("max_iterations", max_iterations, ">= 1");
  if (!(huber_scale_rad > 0.0)) bad("huber_scale_rad", huber_scale_rad, "> 0 rad");
  if (!(function_tolerance > 0.0 && function_tolerance < 1.0))
    bad("function_tolerance", function_tolerance, "0..1");
  if (num_threads < 1 || num_threads > 256) bad("num_threads", num_threads, "1..256");
  if (!(initial_position_bound_rad > 0.0 && initial_position_bound_rad <= 1.0))
    bad("initial_position_bound_rad", initial_position_bound_rad, "0..1 rad");
  if (!(gravity_m_s2 >= 0.0 && gravity_m_s2 < 100.0)) bad("gravity_m_s2", gravity_m_s2, "0..100");
}

const Estimate& ServoFitResult::parameter(const std::string& n) const {
  for (const auto& e : parameters) {
    if (e.name == n) return e;
  }
  throw std::out_of_range("no parameter " + n);
}

std::string ServoFitResult::brief() const {
  return fmt::format(
      "{}: {} iterations, cost {:.4g}, train MAE {:.1f} mrad, holdout MAE {:.1f} mrad, {:.2f} s "
      "({})",
      model_name(model), iterations, cost, 1e3 * train_mae_rad, 1e3 * holdout_mae_rad, fit_time_s,
      termination);
}

ServoFitResult fit_servo(const std::vector<FitLog>& train, const std::vector<FitLog>& holdout,
                         const ServoFitOptions& o) {
  o.validate();
  if (train.empty()) throw std::invalid_argument("fit_servo: no training log");
  const auto t0 = std::chrono::steady_clock::now();
  const bool tf = o.model == ServoModelKind::kTransferFunction;
  const int n_params = tf ? kTf : kPhysical;
  const std::span<const ParameterSpec> specs = parameter_specs(o.model);
  std::vector<double> p = initial_parameters(o.model);
  if (!tf && o.initial_servo) {
    const plant::MotorParams<double>& m = o.initial_servo->motor;
    p[kAlpha] = m.torque_constant_nm_per_a / m.resistance_ohm;
    p[kBeta] = m.torque_constant_nm_per_a * m.torque_constant_nm_per_a / m.resistance_ohm;
    p[kArmature] = m.armature_kg_m2;
    p[kCoulomb] = m.friction.coulomb_nm;
    p[kStaticExcess] = m.friction.static_nm - m.friction.coulomb_nm;
    p[kStribeckV] = m.friction.stribeck_velocity_rad_s;
    p[kViscous] = m.friction.viscous_nm_s_per_rad;
    for (int i = 0; i < kPhysical; ++i) p[i] = std::clamp(p[i], specs[i].lower, specs[i].upper);
  }
  // The model's parameters, then each log's initial position, in one buffer: Ceres orders
  // the covariance's parameter blocks by address, so this keeps that order (and the last
  // digits of σ) independent of the heap.
  std::vector<double> storage(p.size() + train.size());
  std::copy(p.begin(), p.end(), storage.begin());
  double* const params = storage.data();
  double* const initial_positions = storage.data() + p.size();
  ceres::Problem problem;
  size_t n_residuals = 0;
  for (const FitLog& log : train) {
    ceres::CostFunction* cost = nullptr;
    if (tf) {
      cost = new ceres::AutoDiffCostFunction<RolloutCost<kTf>, ceres::DYNAMIC, kTf, 1>(
          new RolloutCost<kTf>{&log, &o}, static_cast<int>(log.position_rad.size()));
    } else {
      cost = new ceres::AutoDiffCostFunction<RolloutCost<kPhysical>, ceres::DYNAMIC, kPhysical, 1>(
          new RolloutCost<kPhysical>{&log, &o}, static_cast<int>(log.position_rad.size()));
    }
    // Each log's initial position is estimated too (a nuisance parameter): starting the
    // rollout from one noisy sample would bias the fit and understate its uncertainty.
    double& q0 = initial_positions[&log - train.data()];
    q0 = log.position_rad[0];
    problem.AddResidualBlock(
        cost, o.robust_loss ? new ceres::HuberLoss(o.huber_scale_rad) : nullptr, params, &q0);
    problem.SetParameterLowerBound(&q0, 0, q0 - o.initial_position_bound_rad);
    problem.SetParameterUpperBound(&q0, 0, q0 + o.initial_position_bound_rad);
    n_residuals += log.position_rad.size();
  }
  for (int i = 0; i < n_params; ++i) {
    problem.SetParameterLowerBound(params, i, specs[i].lower);
    problem.SetParameterUpperBound(params, i, specs[i].upper);
  }
  // Each variant holds the parameters it does not have at zero (or a neutral value).
  const std::vector<int> fixed = tf ? std::vector<int>{} : fixed_parameters(o.model);
  for (const int i : fixed) {
    params[i] = i == kStribeckV ? specs[kStribeckV].initial : 0.0;
  }
  if (o.model == ServoModelKind::kLoadAsymmetric)
    params[kBackDrivenLoadFriction] = params[kLoadFriction];
  if (!fixed.empty()) problem.SetManifold(params, new ceres::SubsetManifold(kPhysical, fixed));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = o.num_threads;
  so.function_tolerance = o.function_tolerance;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  // A fit whose residuals turned non-finite (a load or a gain far out of range) stops here: its
  // covariance would be computed on NaN.
  if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost)) {
    std::string logs;
    for (const FitLog& log : train) logs += (logs.empty() ? "" : ", ") + log.name;
    throw InputError(logs, "",
                     fmt::format("the {} fit failed ({}): the model's residuals are not finite "
                                 "on these logs; check their load, gain and supply metadata",
                                 model_name(o.model), summary.message));
  }
  std::copy(params, params + n_params, p.begin());

  ServoFitResult r;
  r.model = o.model;
  r.cost = summary.final_cost;
  r.iterations = static_cast<int>(summary.iterations.size());
  r.termination = summary.message;
  // A parameter that ended on one of its bounds is not pinned down by the data: it is
  // reported "at bound" without a deviation, and held there for the covariance of the others.
  std::vector<std::string> at_bound(static_cast<size_t>(n_params));
  std::vector<int> held = fixed;
  for (int i = 0; i < n_params; ++i) {
    if (std::find(fixed.begin(), fixed.end(), i) != fixed.end()) continue;
    const double tol = 1e-7 * (specs[i].upper - specs[i].lower);
    if (p[i] <= specs[i].lower + tol) at_bound[static_cast<size_t>(i)] = "lower";
    if (p[i] >= specs[i].upper - tol) at_bound[static_cast<size_t>(i)] = "upper";
    if (!at_bound[static_cast<size_t>(i)].empty()) held.push_back(i);
  }
  if (held.size() != fixed.size()) {
    std::sort(held.begin(), held.end());
    if (static_cast<int>(held.size()) < n_params) {
      problem.SetManifold(params, new ceres::SubsetManifold(n_params, held));
    } else {
      problem.SetParameterBlockConstant(params);
    }
  }
  // Covariance of the fitted parametrisation, scaled by the residual variance.
  const int free_params = n_params - static_cast<int>(held.size()) + static_cast<int>(train.size());
  const double sigma2 = 2.0 * summary.final_cost /
                        std::max<double>(1.0, static_cast<double>(n_residuals) - free_params);
  std::vector<double> cov(n_params * n_params, 0.0);
  {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> blocks = {{params, params}};
    if (covariance.Compute(blocks, &problem)) {
      covariance.GetCovarianceBlock(params, params, cov.data());
      for (double& c : cov) c *= sigma2;
    }
  }
  // Correlated residuals carry fewer independent samples than they have: scale by the
  // integrated autocorrelation time (each log's residuals from its fitted initial position).
  {
    double samples = 0.0, independent = 0.0;
    for (size_t i = 0; i < train.size(); ++i) {
      const FitLog& log = train[i];
      std::vector<double> q(log.position_rad.size());
      if (tf) {
        rollout_tf<double>(params, initial_positions[i], log, o, q.data());
      } else {
        rollout_physical<double>(params, initial_positions[i], log, o, q.data());
      }
      std::vector<double> res;
      for (size_t k = 0; k < q.size(); ++k) {
        if (tf && log.torque_on[k] < 0.5) continue;
        res.push_back(q[k] - log.position_rad[k]);
      }
      const double n = static_cast<double>(res.size());
      samples += n;
      independent += n / integrated_autocorrelation_samples(res);
    }
    r.covariance_inflation = independent > 0.0 ? std::max(1.0, samples / independent) : 1.0;
    for (double& c : cov) c *= r.covariance_inflation;
  }
  r.covariance = cov;
  auto sd = [&](int i) { return std::sqrt(std::max(0.0, cov[i * n_params + i])); };
  auto c = [&](int i, int j) { return cov[i * n_params + j]; };
  // Every row of the table as it is reported: the fitted value, except k_t, R and τ_s.
  std::vector<double> value = p, stddev(static_cast<size_t>(n_params));
  for (int i = 0; i < n_params; ++i) stddev[static_cast<size_t>(i)] = sd(i);
  if (!tf) {
    const double a = p[kAlpha], b = p[kBeta];
    // Delta method for k_t = β/α and R = β/α².
    const double dkt_da = -b / (a * a), dkt_db = 1.0 / a;
    const double dr_da = -2.0 * b / (a * a * a), dr_db = 1.0 / (a * a);
    const double var_kt = dkt_da * dkt_da * c(kAlpha, kAlpha) +
                          2 * dkt_da * dkt_db * c(kAlpha, kBeta) +
                          dkt_db * dkt_db * c(kBeta, kBeta);
    const double var_r = dr_da * dr_da * c(kAlpha, kAlpha) + 2 * dr_da * dr_db * c(kAlpha, kBeta) +
                         dr_db * dr_db * c(kBeta, kBeta);
    const double var_s =
        c(kCoulomb, kCoulomb) + c(kStaticExcess, kStaticExcess) + 2 * c(kCoulomb, kStaticExcess);
    value[kAlpha] = b / a;
    stddev[kAlpha] = std::sqrt(std::max(0.0, var_kt));
    value[kBeta] = b / (a * a);
    stddev[kBeta] = std::sqrt(std::max(0.0, var_r));
    value[kStaticExcess] = p[kCoulomb] + p[kStaticExcess];
    stddev[kStaticExcess] = std::sqrt(std::max(0.0, var_s));
    r.torque_per_volt_nm_per_v = a;
    r.torque_per_volt_stddev = sd(kAlpha);
    r.back_emf_damping_nm_s_per_rad = b;
    r.back_emf_damping_stddev = sd(kBeta);
    if (sd(kAlpha) > 0.0 && sd(kBeta) > 0.0) {
      r.torque_per_volt_back_emf_correlation =
          std::clamp(c(kAlpha, kBeta) / (sd(kAlpha) * sd(kBeta)), -1.0, 1.0);
    }
  }
  for (size_t i = 0; i < specs.size(); ++i) {
    Estimate e{std::string(specs[i].reported_name),
               std::string(specs[i].reported_unit),
               value[i],
               stddev[i],
               at_bound[i],
               0.0};
    if (!e.at_bound.empty()) e.stddev = 0.0;
    r.parameters.push_back(e);
  }
  r.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const FitLog& log : train) r.train.push_back(score(p, o.model, log, o));
  r.holdout = score_logs(r, holdout, o);
  update_means(r);
  return r;
}

std::vector<LogScore> score_logs(const ServoFitResult& fit, const std::vector<FitLog>& logs,
                                 const ServoFitOptions& o) {
  std::vector<LogScore> out;
  for (const FitLog& l : logs) out.push_back(score_rollout(simulate_fit(fit, l, o), l, fit.model));
  return out;
}

void update_means(ServoFitResult& r) {
  auto mean = [](const std::vector<LogScore>& v, double LogScore::*field) {
    double s = 0.0;
    for (const auto& x : v) s += x.*field;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  r.train_mae_rad = mean(r.train, &LogScore::mae_rad);
  r.holdout_mae_rad = mean(r.holdout, &LogScore::mae_rad);
  r.train_torque_on_mae_rad = mean(r.train, &LogScore::torque_on_mae_rad);
  r.holdout_torque_on_mae_rad = mean(r.holdout, &LogScore::torque_on_mae_rad);
}

namespace detail {

void evaluate_residuals(ServoModelKind kind, const std::vector<double>& p, const FitLog& log,
                        const ServoFitOptions& o, std::vector<double>& residuals,
                        std::vector<double>* jacobian) {
  const bool tf = kind == ServoModelKind::kTransferFunction;
  const int n_params = tf ? kTf : kPhysical;
  if (static_cast<int>(p.size()) != n_params)
    throw std::invalid_argument("evaluate_residuals: wrong parameter count");
  const int n = static_cast<int>(log.position_rad.size());
  std::unique_ptr<ceres::CostFunction> cost;
  if (tf) {
    cost.reset(new ceres::AutoDiffCostFunction<RolloutCost<kTf>, ceres::DYNAMIC, kTf, 1>(
        new RolloutCost<kTf>{&log, &o}, n));
  } else {
    cost.reset(
        new ceres::AutoDiffCostFunction<RolloutCost<kPhysical>, ceres::DYNAMIC, kPhysical, 1>(
            new RolloutCost<kPhysical>{&log, &o}, n));
  }
  residuals.assign(n, 0.0);
  const double q0 = log.position_rad[0];
  const double* params[] = {p.data(), &q0};
  if (jacobian) {
    jacobian->assign(static_cast<size_t>(n) * n_params, 0.0);
    double* jac[] = {jacobian->data(), nullptr};
    cost->Evaluate(params, residuals.data(), jac);
  } else {
    cost->Evaluate(params, residuals.data(), nullptr);
  }
}

}  // namespace detail

ServoFitResult fit_servo_segmented(const std::vector<FitLog>& train,
                                   const std::vector<FitLog>& holdout, const ServoFitOptions& o,
                                   double segment_s) {
  if (!(segment_s > 0.0)) return fit_servo(train, holdout, o);
  std::vector<FitLog> segments;
  for (const FitLog& l : train) {
    for (FitLog& seg : split_log(l, segment_s)) segments.push_back(std::move(seg));
  }
  ServoFitResult r = fit_servo(segments, holdout, o);
  r.train = score_logs(r, train, o);  // score the whole training logs, not the segments
  update_means(r);
  return r;
}

void use_robot_servo(const plant::RobotDescription& robot, const std::string& joint,
                     ServoFitOptions& o) {
  const int j = robot.arm.joint_index(joint);
  if (j < 0) {
    throw InputError("--joint", "", fmt::format("'{}' is not a joint of {}", joint, robot.name));
  }
  const plant::ServoModel& servo = robot.servos[static_cast<size_t>(j)].servo;
  o.p_divisor = servo.firmware.p_divisor;
  o.pwm_limit_raw = servo.firmware.pwm_limit_raw;
  o.initial_servo = servo;
}

std::vector<double> fitted_parameters(const ServoFitResult& fit) {
  std::vector<double> p;
  for (const ParameterSpec& spec : parameter_specs(fit.model)) {
    // A row an older file does not have is one its model held at 0.
    bool found = false;
    for (const Estimate& e : fit.parameters) {
      if (e.name == spec.reported_name) {
        p.push_back(e.value);
        found = true;
        break;
      }
    }
    if (!found) {
      if (spec.name != "load_static_excess_ratio" && spec.name != "back_driven_load_friction_ratio")
        throw std::out_of_range("no parameter " + std::string(spec.reported_name));
      p.push_back(0.0);
    }
  }
  if (fit.model != ServoModelKind::kTransferFunction) {  // back from k_t, R and τ_s
    const double kt = p[kAlpha], r = p[kBeta];
    p[kAlpha] = kt / r;
    p[kBeta] = kt * kt / r;
    p[kStaticExcess] -= p[kCoulomb];
  }
  return p;
}

std::vector<double> simulate_fit(const ServoFitResult& fit, const FitLog& log,
                                 const ServoFitOptions& o) {
  return rollout(fitted_parameters(fit), fit.model, log, o);
}

}  // namespace smc::identify
