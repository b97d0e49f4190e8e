// Identification against independent truth: synthetic pendulum1 logs made by the Bullet plant
// from known servo parameters must give them back; the reported standard deviations must
// match the spread over noise seeds; automatic derivatives through the rollout must match
// finite differences; the real XL330 logs must validate on the held-out gain.
#include "smc/identify/servo_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "residuals.h"  // identify/src: detail::evaluate_residuals
#include "smc/common/error.h"
#include "smc/identify/log_io.h"
#include "synthetic_logs.h"

namespace smc::identify {
namespace {

const std::map<std::string, double>& truth() {
  static const std::map<std::string, double> t = [] {
    const plant::ServoModel s = plant::load_robot("pendulum1").servos[0].servo;
    return std::map<std::string, double>{
        {"torque_constant_nm_per_a", s.motor.torque_constant_nm_per_a},
        {"resistance_ohm", s.motor.resistance_ohm},
        {"armature_kg_m2", s.motor.armature_kg_m2},
        {"coulomb_nm", s.motor.friction.coulomb_nm},
        {"static_nm", s.motor.friction.static_nm},
        {"stribeck_velocity_rad_s", s.motor.friction.stribeck_velocity_rad_s},
        {"viscous_nm_s_per_rad", s.motor.friction.viscous_nm_s_per_rad}};
  }();
  return t;
}

TEST(SyntheticPendulum, PhysicalParametersAreRecoveredWithinTwoPercent) {
  ServoFitOptions o;
  o.model = ServoModelKind::kStribeck;
  const ServoFitResult r = fit_servo(synthetic_logs(1, 0.0), {}, o);
  std::printf("[ info ] %s\n", r.brief().c_str());
  for (const auto& [name, value] : truth()) {
    const Estimate& e = r.parameter(name);
    std::printf("[ info ]   %-26s true %.6g  fitted %.6g ± %.2g  (%+.2f%%)\n", name.c_str(), value,
                e.value, e.stddev, 100.0 * (e.value / value - 1.0));
    EXPECT_NEAR(e.value / value, 1.0, 0.02) << name;
  }
  EXPECT_LT(r.train_mae_rad, 2e-3);
}

TEST(SyntheticPendulum, AFitWhoseResidualsTurnNonFiniteStopsWithAnErrorNotACovariance) {
  // A pendulum 1e300 m long (what a log's metadata held, before the readers bounded it): the
  // rollout's torques overflow, the residuals are NaN from the first evaluation.
  std::vector<FitLog> logs = synthetic_logs(1, 0.0);
  for (FitLog& l : logs) l.load_length_m = 1e300;
  ServoFitOptions o;
  o.model = ServoModelKind::kStribeck;
  try {
    fit_servo(logs, {}, o);
    FAIL() << "the fit returned";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the stribeck fit failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("residuals are not finite"), std::string::npos);
  }
}

TEST(SyntheticPendulum, ReportedDeviationsMatchTheSpreadOverNoiseSeeds) {
  ServoFitOptions o;
  o.model = ServoModelKind::kStribeck;
  constexpr int kSeeds = 20;
  std::map<std::string, std::vector<double>> values, reported;
  for (int seed = 0; seed < kSeeds; ++seed) {
    const ServoFitResult r = fit_servo(synthetic_logs(100 + seed, 0.002), {}, o);
    for (const auto& [name, v] : truth()) {
      values[name].push_back(r.parameter(name).value);
      reported[name].push_back(r.parameter(name).stddev);
    }
  }
  for (const auto& [name, v] : values) {
    double mean = 0.0, var = 0.0, rep = 0.0;
    for (const double x : v) mean += x / kSeeds;
    for (const double x : v) var += (x - mean) * (x - mean) / (kSeeds - 1);
    for (const double x : reported[name]) rep += x / kSeeds;
    const double ratio = rep / std::sqrt(var);
    std::printf(
        "[ info ]   %-26s spread %.3g, mean reported stddev %.3g (ratio %.2f), bias %+.2f%%\n",
        name.c_str(), std::sqrt(var), rep, ratio, 100.0 * (mean / truth().at(name) - 1.0));
    EXPECT_GT(ratio, 1.0 / 1.5) << name;
    EXPECT_LT(ratio, 1.5) << name;
  }
}

// The Monte Carlo prediction band against the delta method: for small uncertainties the
// half-width of the 95% band is 1.96 · sqrt(J Σ Jᵀ) per sample, J the rollout's Jacobian
// (automatic differentiation). A zero covariance gives a zero-width band on the rollout.
TEST(PredictionBandTest, MatchesTheDeltaMethodAndCollapsesWithoutUncertainty) {
  ServoFitOptions o;
  o.model = ServoModelKind::kStribeck;
  std::vector<FitLog> logs = synthetic_logs(7, 0.002);
  ServoFitResult r = fit_servo(logs, {}, o);
  const FitLog& log = logs[0];
  const std::vector<double> nominal = simulate_fit(r, log, o);
  const PredictionBand band = prediction_band(r, log, o, 400, 0.95, 3);
  std::vector<double> residuals, jac;
  const std::vector<double> p = fitted_parameters(r);
  detail::evaluate_residuals(r.model, p, log, o, residuals, &jac);
  const size_t n = p.size(), m = nominal.size();
  const auto md = static_cast<double>(m);
  ASSERT_EQ(band.lower_rad.size(), m);
  double mc = 0.0, delta = 0.0;
  size_t inside = 0;
  for (size_t k = 0; k < m; ++k) {
    double var = 0.0;
    for (size_t i = 0; i < n; ++i)
      for (size_t j = 0; j < n; ++j)
        var += jac[k * n + i] * r.covariance[i * n + j] * jac[k * n + j];
    delta += 1.96 * std::sqrt(std::max(0.0, var));
    mc += 0.5 * (band.upper_rad[k] - band.lower_rad[k]);
    if (band.lower_rad[k] <= nominal[k] + 1e-12 && nominal[k] <= band.upper_rad[k] + 1e-12)
      ++inside;
  }
  std::printf(
      "[ info ] band half-width, mean over the log: Monte Carlo %.3g mrad, delta method "
      "%.3g mrad; nominal inside the band at %.1f%% of samples\n",
      1e3 * mc / md, 1e3 * delta / md, 100.0 * static_cast<double>(inside) / md);
  EXPECT_GT(delta, 0.0);
  EXPECT_NEAR(mc / delta, 1.0, 0.15);
  EXPECT_GT(static_cast<double>(inside) / md, 0.95);
  std::fill(r.covariance.begin(), r.covariance.end(), 0.0);
  const PredictionBand flat = prediction_band(r, log, o, 10);
  for (size_t k = 0; k < m; ++k) {
    EXPECT_DOUBLE_EQ(flat.lower_rad[k], nominal[k]);
    EXPECT_DOUBLE_EQ(flat.upper_rad[k], nominal[k]);
  }
  EXPECT_THROW(prediction_band(r, log, o, 1), std::invalid_argument);
}

TEST(Derivatives, AutomaticJacobianMatchesFiniteDifferences) {
  std::vector<FitLog> logs = synthetic_logs(7, 0.0);
  const FitLog& log = logs[0];
  ServoFitOptions o;
  o.quantize = false;  // the quantised rollout is piecewise constant: no finite differences
  for (const ServoModelKind kind :
       {ServoModelKind::kLoadDependent, ServoModelKind::kTransferFunction}) {
    std::vector<double> p = initial_parameters(kind);
    if (kind == ServoModelKind::kLoadDependent) p[8] = 0.05;
    std::vector<double> r, jac;
    detail::evaluate_residuals(kind, p, log, o, r, &jac);
    const size_t n = r.size(), m = p.size();
    double worst = 0.0;
    for (size_t j = 0; j < m; ++j) {
      const double h = 1e-6 * std::max(1e-3, std::abs(p[j]));
      std::vector<double> pp = p, pm = p, rp, rm;
      pp[j] += h;
      pm[j] -= h;
      detail::evaluate_residuals(kind, pp, log, o, rp, nullptr);
      detail::evaluate_residuals(kind, pm, log, o, rm, nullptr);
      double num = 0.0, den = 0.0;
      for (size_t k = 0; k < n; ++k) {
        const double fd = (rp[k] - rm[k]) / (2 * h);
        num += (fd - jac[k * m + j]) * (fd - jac[k * m + j]);
        den += fd * fd;
      }
      const double rel = std::sqrt(num / std::max(den, 1e-300));
      worst = std::max(worst, rel);
      // The delays enter through linear interpolation between ticks (piecewise linear in the
      // delay), so a central difference straddling a tick boundary averages two slopes there:
      // agreement is looser for them than for the smooth parameters.
      const bool delay = (kind == ServoModelKind::kTransferFunction && j == 3) ||
                         (kind != ServoModelKind::kTransferFunction && j == 9);
      EXPECT_LT(rel, delay ? 1e-2 : 1e-6) << model_name(kind) << " parameter " << j;
    }
    std::printf("[ info ] %s: worst relative Jacobian column difference %.2e\n", model_name(kind),
                worst);
  }
}

std::string dataset(const std::string& name) {
  return std::string(SMC_SOURCE_DIR) + "/datasets/xl330-pendulum/processed/" + name + ".json";
}

TEST(RealXl330, FitOnKp100And200ValidatesOnKp400) {
  std::vector<FitLog> train, holdout;
  for (const char* n : {"2026-01-15_10h28m10", "2026-01-15_10h28m17", "2026-01-15_10h28m24",
                        "2026-01-15_10h28m32", "2026-01-15_10h28m42", "2026-01-15_10h28m49",
                        "2026-01-15_10h28m57", "2026-01-15_10h29m04"}) {
    train.push_back(make_fit_log(resample(import_pendulum_json(dataset(n)), 0.005), n, "pendulum"));
  }
  for (const char* n : {"2026-01-15_10h29m14", "2026-01-15_10h29m21", "2026-01-15_10h29m29",
                        "2026-01-15_10h29m37"}) {
    holdout.push_back(
        make_fit_log(resample(import_pendulum_json(dataset(n)), 0.005), n, "pendulum"));
  }
  ASSERT_EQ(train[0].kp, 100.0);
  ASSERT_EQ(holdout[0].kp, 400.0);
  ServoFitOptions o;  // default: the load-dependent model
  const ServoFitResult r = fit_servo(train, holdout, o);
  std::printf("[ info ] %s\n", r.brief().c_str());
  EXPECT_LE(r.holdout_mae_rad, 0.050);
  EXPECT_LT(r.train_mae_rad, r.holdout_mae_rad + 0.02);
}

}  // namespace
}  // namespace smc::identify

namespace smc::identify {
namespace {

// A log whose positions come from the delayed second-order transfer function itself, with
// known parameters, quantised to ticks and with sensor noise: the transfer-function fit must
// give the parameters back.
FitLog transfer_function_log(const std::vector<double>& truth, std::uint64_t seed, double noise) {
  FitLog log;
  log.name = "tf-synthetic";
  log.period_s = 0.005;
  log.kp = 400;
  log.load_mass_kg = 0.49;
  log.load_length_m = 0.1;
  const auto traj = plant::make_multisine({{0.0}, {0.6}, {0.3, 0.8, 1.7, 2.9}, 8.0, 0.5});
  plant::TrajectorySample s;
  for (int k = 0; k <= 1600; ++k) {
    traj->sample(0.005 * k, s);
    log.goal_rad.push_back(s.position_rad[0]);
    log.supply_v.push_back(7.4);
    log.torque_on.push_back(1.0);
  }
  log.position_rad.assign(log.goal_rad.size(), 0.0);
  ServoFitResult model;
  model.model = ServoModelKind::kTransferFunction;
  const char* names[] = {"omega_n", "zeta", "dc_gain", "delay", "bias"};
  for (size_t i = 0; i < truth.size(); ++i)
    model.parameters.push_back({names[i], "", truth[i], 0.0, "", 0.0});
  std::vector<double> q = simulate_fit(model, log, ServoFitOptions{});
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, noise);
  const double tick = 2 * 3.14159265358979323846 / 4096;
  for (size_t k = 0; k < q.size(); ++k)
    log.position_rad[k] = std::round((q[k] + normal(rng)) / tick) * tick;
  return log;
}

TEST(SyntheticTransferFunction, ParametersAreRecoveredAndDeviationsMatchTheSpread) {
  const std::vector<double> truth = {14.0, 0.35, 0.8, 0.012, 0.02};  // ω_n, ζ, K, T_d, bias
  const char* names[] = {"omega_n", "zeta", "dc_gain", "delay", "bias"};
  ServoFitOptions o;
  o.model = ServoModelKind::kTransferFunction;
  constexpr int kSeeds = 20;
  std::vector<std::vector<double>> values(5), reported(5);
  for (int seed = 0; seed < kSeeds; ++seed) {
    const ServoFitResult r = fit_servo({transfer_function_log(truth, 500 + seed, 0.002)}, {}, o);
    for (int i = 0; i < 5; ++i) {
      values[i].push_back(r.parameter(names[i]).value);
      reported[i].push_back(r.parameter(names[i]).stddev);
    }
  }
  for (int i = 0; i < 5; ++i) {
    double mean = 0.0, var = 0.0, rep = 0.0;
    for (const double x : values[i]) mean += x / kSeeds;
    for (const double x : values[i]) var += (x - mean) * (x - mean) / (kSeeds - 1);
    for (const double x : reported[i]) rep += x / kSeeds;
    std::printf(
        "[ info ]   %-8s true %.4g fitted %.5g (%+.2f%%), spread %.2g, reported %.2g (ratio "
        "%.2f)\n",
        names[i], truth[i], mean, 100 * (mean / truth[i] - 1), std::sqrt(var), rep,
        rep / std::sqrt(var));
    EXPECT_NEAR(mean / truth[i], 1.0, 0.02) << names[i];
    EXPECT_GT(rep / std::sqrt(var), 1.0 / 1.5) << names[i];
    EXPECT_LT(rep / std::sqrt(var), 1.5) << names[i];
  }
}

TEST(FrictionBoundTest, CoversTheRequestedShareOfSamples) {
  ServoFitOptions o;
  o.model = ServoModelKind::kStribeck;
  const std::vector<FitLog> logs = synthetic_logs(3, 0.0);
  const ServoFitResult r = fit_servo(logs, {}, o);
  const FrictionBound b = friction_bound(r, logs, o, 0.99);
  std::printf("[ info ] bound %.4f + %.4f|q| + %.5f q̇², coverage %.4f of %zu\n", b.v0_nm,
              b.v1_nm_per_rad, b.v2_nm_s2_per_rad2, b.coverage_achieved, b.samples);
  EXPECT_GE(b.coverage_achieved, 0.99);
  EXPECT_LT(b.coverage_achieved, 0.995);  // the smallest bound: not much more than asked
  EXPECT_GE(b.v0_nm, 0.0);
  EXPECT_GE(b.v1_nm_per_rad, 0.0);
  EXPECT_GE(b.v2_nm_s2_per_rad2, 0.0);
}

}  // namespace
}  // namespace smc::identify

namespace smc::identify {
namespace {

// An arm joint as the load (cool3's shoulder, the other joints holding): the one-joint model
// ignores the other joints' compliance, so this is approximate; the test pins down how close.
// Its armature takes up what the model leaves out, and moves with any change to the plant:
// measured +35% (k_t/R −2.2%), +24% before the plant's friction solve kept its inverse mass
// matrix fresh (plant.cpp, kInverseMassRefreshRad). The whole-arm fit is what gets it right.
TEST(ArmJoint, Cool3ShoulderFromSyntheticLogsIsApproximate) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const plant::PlantModel model(robot);
  std::vector<FitLog> logs;
  const std::vector<double> home = robot.home_rad, amp{0.0, 0.5, 0.0};
  std::vector<std::unique_ptr<plant::Trajectory>> trajs;
  trajs.push_back(plant::make_multisine({home, amp, {0.2, 0.5, 0.9}, 8.0, 0.5}));
  trajs.push_back(plant::make_chirp({home, amp, 0.1, 3.0, 8.0, 0.5}));
  trajs.push_back(plant::make_steps({home, {0.0, 0.4, 0.0}, 1.0, 8.0}));
  for (size_t i = 0; i < trajs.size(); ++i) {
    plant::OpenLoopOptions rec;
    if (i == 2) rec.torque_off = {{6.0, 6.4}};
    logs.push_back(make_arm_fit_log(plant::record_open_loop(model, *trajs[i], rec),
                                    "cool3-" + std::to_string(i), "shoulder", robot));
  }
  ServoFitOptions o;
  o.model = ServoModelKind::kStribeck;
  o.p_divisor = 128;
  o.initial_servo = robot.servos[1].servo;
  const ServoFitResult r = fit_servo(logs, {}, o);
  std::printf("[ info ] cool3 shoulder: %s\n", r.brief().c_str());
  const plant::MotorParams<double>& truth = robot.servos[1].servo.motor;
  const double kt = r.parameter("torque_constant_nm_per_a").value;
  const double res = r.parameter("resistance_ohm").value;
  std::printf("[ info ]   k_t %.4g (true %.4g), R %.4g (%.4g), J_a %.4g (%.4g)\n", kt,
              truth.torque_constant_nm_per_a, res, truth.resistance_ohm,
              r.parameter("armature_kg_m2").value, truth.armature_kg_m2);
  EXPECT_LT(r.train_mae_rad, 0.015);
  EXPECT_NEAR(kt / res, truth.torque_constant_nm_per_a / truth.resistance_ohm,
              0.1 * truth.torque_constant_nm_per_a / truth.resistance_ohm);
  EXPECT_NEAR(r.parameter("armature_kg_m2").value, truth.armature_kg_m2,
              0.45 * truth.armature_kg_m2);
}

}  // namespace
}  // namespace smc::identify
