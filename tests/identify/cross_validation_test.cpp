// Cross-validation: the folds it makes, and on a known plant (the synthetic pendulum, whose
// model is right) the out-of-fold error stays near the training error; the held-out logs
// never change what is chosen.
#include "smc/identify/cross_validation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "smc/identify/identify_run.h"
#include "synthetic_logs.h"

namespace smc::identify {
namespace {

FitLog log_at(double kp, const std::string& name) {
  FitLog l;
  l.kp = kp;
  l.name = name;
  return l;
}

TEST(CrossValidation, LeavesOneGainOutElseOneLogOut) {
  const CvPlan gains = plan_cross_validation(
      {log_at(200, "a"), log_at(100, "b"), log_at(200, "c"), log_at(100, "dir/d.json")});
  EXPECT_EQ(gains.scheme, "leave-one-gain-out");
  ASSERT_EQ(gains.folds.size(), 2u);
  EXPECT_EQ(gains.labels[0], "kp 100");
  EXPECT_EQ(gains.folds[0], (std::vector<size_t>{1, 3}));
  EXPECT_EQ(gains.folds[1], (std::vector<size_t>{0, 2}));
  const CvPlan logs = plan_cross_validation({log_at(100, "a"), log_at(100, "dir/b.json")});
  EXPECT_EQ(logs.scheme, "leave-one-log-out");
  ASSERT_EQ(logs.folds.size(), 2u);
  EXPECT_EQ(logs.labels[1], "b.json");
  EXPECT_EQ(plan_cross_validation({log_at(100, "a")}).scheme, "none");
  EXPECT_TRUE(plan_cross_validation({log_at(100, "a")}).folds.empty());
}

TEST(CrossValidation, TheRightModelPredictsTheGainItDidNotSee) {
  // pendulum1 at kp 200 and 400: the Stribeck model is the plant's own, so fitted on one gain
  // it must predict the other nearly as well as it fits its own.
  const std::vector<FitLog> logs = synthetic_logs(11, 0.0005);
  ServoFitOptions o;
  o.model = ServoModelKind::kStribeck;
  const CvPlan plan = plan_cross_validation(logs);
  ASSERT_EQ(plan.scheme, "leave-one-gain-out");
  const CvResult cv = cross_validate(logs, plan, o, 0.0);
  ASSERT_EQ(cv.folds.size(), 2u);
  const ServoFitResult all = fit_servo(logs, {}, o);
  std::printf("[ info ] train %.2f mrad, CV %.2f mrad (folds %.2f, %.2f)\n",
              1e3 * all.train_mae_rad, 1e3 * cv.mae_rad, 1e3 * cv.folds[0].mae_rad,
              1e3 * cv.folds[1].mae_rad);
  EXPECT_LE(cv.mae_rad, 1.3 * all.train_mae_rad + 0.0005);
  for (const CvFold& f : cv.folds) {
    ASSERT_EQ(f.left_out.size(), 3u);
    EXPECT_EQ(f.left_out[0].residual_rad.size(), logs[0].position_rad.size());
  }
  // The 95% band calibrated on one gain holds about 95% of the other gain's samples.
  const BandCalibration band = calibrate_band(logs, plan, cv, o);
  std::printf("[ info ] band: %.2f mrad x (1 + %g/rad |e|), holds %.1f%% in CV\n",
              1e3 * band.model_error_rad, band.model_error_growth_per_rad, 100 * band.cv_coverage);
  EXPECT_GE(band.cv_coverage, 0.90);
  EXPECT_LE(band.cv_coverage, 0.99);
}

TEST(CrossValidation, TheHeldOutLogsDoNotChangeTheChoice) {
  std::vector<FitLog> logs = synthetic_logs(12, 0.0005);
  const std::vector<FitLog> holdout = {logs.back()};
  logs.pop_back();
  IdentifyRunOptions o;
  o.models = {ServoModelKind::kCoulombViscous, ServoModelKind::kStribeck};
  const IdentifyRunResult without = run_identification(logs, {}, o);
  const IdentifyRunResult with = run_identification(logs, holdout, o);
  EXPECT_EQ(without.selected_by, "cv_mae_rad");
  EXPECT_EQ(with.chosen, without.chosen);
  EXPECT_EQ(with.candidates[0].cv.mae_rad, without.candidates[0].cv.mae_rad);
  // The jackknife over two folds is half the distance between the two fold fits.
  const IdentifyCandidate& c = with.candidates[with.chosen];
  ASSERT_EQ(c.cv.folds.size(), 2u);
  for (const char* name : {"torque_constant_nm_per_a", "coulomb_nm"}) {
    const double a = c.cv.folds[0].fit.parameter(name).value;
    const double b = c.cv.folds[1].fit.parameter(name).value;
    EXPECT_NEAR(c.fit.parameter(name).cv_stddev, 0.5 * std::abs(a - b), 1e-12) << name;
    EXPECT_GT(c.fit.parameter(name).cv_stddev, 0.0) << name;
  }
  // Only the chosen candidate is scored on the held-out logs.
  for (size_t i = 0; i < with.candidates.size(); ++i)
    EXPECT_EQ(with.candidates[i].fit.holdout.size(), i == with.chosen ? 1u : 0u);
}

}  // namespace
}  // namespace smc::identify
