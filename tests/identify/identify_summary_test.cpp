// The `smc identify --json` summary: the keys the command writes, and JSON → struct → JSON
// unchanged.
#include "smc/identify/identify_summary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "smc/identify/model_selection.h"

namespace smc::identify {
namespace {

ServoFitResult result(ServoModelKind kind, double train_mae, double holdout_mae) {
  ServoFitResult r;
  r.model = kind;
  for (const ParameterSpec& s : parameter_specs(kind)) {
    r.parameters.push_back({std::string(s.reported_name), std::string(s.reported_unit), s.initial,
                            0.1 * s.initial, "", 0.0});
  }
  r.train = {{"a.csv", train_mae, 0.0, 0.9}};
  if (holdout_mae > 0.0) r.holdout = {{"b.csv", holdout_mae, 0.0, 0.8}};
  r.train_mae_rad = train_mae;
  r.holdout_mae_rad = holdout_mae;
  r.cost = 1.5;
  r.iterations = 7;
  r.fit_time_s = 0.25;
  r.torque_per_volt_nm_per_v = 0.18;
  r.torque_per_volt_stddev = 0.003;
  r.back_emf_damping_nm_s_per_rad = 0.04;
  r.back_emf_damping_stddev = 0.0007;
  return r;
}

std::set<std::string> keys(const nlohmann::json& j) {
  std::set<std::string> out;
  for (const auto& [k, v] : j.items()) out.insert(k);
  return out;
}

// A run as run_identification leaves it: three candidates, the second chosen, with a
// leave-one-gain-out cross-validation of two folds.
IdentifyRunResult run_of(const std::vector<ServoFitResult>& fits, size_t chosen) {
  IdentifyRunResult run;
  for (const ServoFitResult& f : fits) {
    IdentifyCandidate c;
    c.options.model = f.model;
    c.fit = f;
    c.cv.scheme = "leave-one-gain-out";
    for (const char* label : {"kp 100", "kp 200"}) {
      CvFold fold;
      fold.label = label;
      fold.mae_rad = 2 * f.train_mae_rad;
      fold.torque_on_mae_rad = 2 * f.train_mae_rad;
      fold.train_mae_rad = f.train_mae_rad;
      CvLogScore l;
      l.score.name = std::string("logs/") + label + ".json";
      l.score.mae_rad = fold.mae_rad;
      l.score.torque_on_mae_rad = fold.mae_rad;
      fold.left_out.push_back(l);
      c.cv.folds.push_back(fold);
    }
    c.cv.mae_rad = 2 * f.train_mae_rad;
    c.cv.torque_on_mae_rad = c.cv.mae_rad;
    run.candidates.push_back(c);
  }
  run.chosen = chosen;
  run.selected_by = "cv_mae_rad";
  return run;
}

TEST(IdentifySummary, HasTheKeysOfTheCommandAndRoundTrips) {
  const std::vector<ServoFitResult> fits = {result(ServoModelKind::kStribeck, 0.05, 0.06),
                                            result(ServoModelKind::kLoadDependent, 0.03, 0.04),
                                            result(ServoModelKind::kTransferFunction, 0.07, 0.2)};
  const size_t chosen = select_model({0.05, 0.03, 0.07});
  ASSERT_EQ(chosen, 1u);
  const IdentifyRunResult run = run_of(fits, chosen);
  FrictionBound b;
  b.v0_nm = 0.4;
  b.coverage_achieved = 0.99;
  const IdentificationFile file = make_identification_file(
      fits[chosen], "pendulum", {{100, 7.3, 0.38, 0.006}}, b, "fnv1a64:1", "smc identify");
  const nlohmann::json j = make_identify_summary(run, file, "out/identify");
  EXPECT_EQ(keys(j),
            (std::set<std::string>{"back_emf_damping_nm_s_per_rad", "covariance_inflation",
                                   "cv_folds", "cv_mae_rad", "cv_scheme", "fit_time_s",
                                   "friction_bound", "holdout_mae_rad", "label", "logs_hash",
                                   "model", "models", "out", "parameters", "per_log", "selected_by",
                                   "stiffness_nm_per_rad", "train_mae_rad"}));
  // Only the chosen candidate was scored on the held-out logs.
  EXPECT_EQ(
      keys(j["models"][0]),
      (std::set<std::string>{"cost", "cv_folds", "cv_mae_rad", "cv_scheme", "cv_torque_on_mae_rad",
                             "fit_time_s", "iterations", "label", "loss", "model", "parameters",
                             "per_log", "segment_s", "train_mae_rad", "train_torque_on_mae_rad"}));
  EXPECT_TRUE(j["models"][1].contains("holdout_mae_rad"));
  EXPECT_EQ(j["models"][0]["per_log"].size(), 1u);  // its training log only
  EXPECT_EQ(j["models"][1]["per_log"].size(), 2u);  // the chosen: training and held out
  EXPECT_EQ(keys(j["cv_folds"][0]), (std::set<std::string>{"label", "logs", "mae_rad",
                                                           "torque_on_mae_rad", "train_mae_rad"}));
  EXPECT_EQ(j["cv_folds"][1]["label"], "kp 200");
  EXPECT_DOUBLE_EQ(j["cv_mae_rad"].get<double>(), 0.06);
  EXPECT_EQ(keys(j["stiffness_nm_per_rad"][0]), (std::set<std::string>{"kp", "stddev", "value"}));
  EXPECT_EQ(
      keys(j["friction_bound"]),
      (std::set<std::string>{"coverage_achieved", "v0_nm", "v1_nm_per_rad", "v2_nm_s2_per_rad2"}));
  EXPECT_EQ(keys(j["per_log"][0]),
            (std::set<std::string>{"mae_rad", "name", "residual_lag1_autocorrelation", "rms_rad",
                                   "role"}));
  EXPECT_EQ(j["model"], "load-dependent");
  EXPECT_EQ(j["per_log"][1]["role"], "holdout");
  EXPECT_EQ(j["parameters"]["resistance_ohm"]["unit"], "Ω");
  const IdentifySummary s = j.get<IdentifySummary>();
  EXPECT_EQ(s.chosen.model, "load-dependent");
  EXPECT_EQ(s.chosen.iterations, 7);
  EXPECT_EQ(s.models.size(), 3u);
  EXPECT_EQ(nlohmann::json(s), j);
}

TEST(IdentifySummary, TransferFunctionHasNoDerivedKeys) {
  const std::vector<ServoFitResult> fits = {result(ServoModelKind::kTransferFunction, 0.07, 0.0)};
  const IdentificationFile file =
      make_identification_file(fits[0], "j", {}, std::nullopt, "fnv1a64:2", "t");
  const nlohmann::json j = make_identify_summary(run_of(fits, 0), file, "o");
  for (const char* k : {"stiffness_nm_per_rad", "back_emf_damping_nm_s_per_rad", "friction_bound"})
    EXPECT_FALSE(j.contains(k)) << k;
  EXPECT_EQ(nlohmann::json(j.get<IdentifySummary>()), j);
}

TEST(ModelSelection, LowestScoreFirstOnTies) {
  using K = ServoModelKind;
  EXPECT_EQ(select_model({0.05, 0.04}), 1u);
  EXPECT_EQ(select_model({0.02, 0.02}), 0u);
  EXPECT_EQ(select_model({std::nan(""), 0.02}), 1u);
  EXPECT_THROW(select_model({}), std::invalid_argument);
  EXPECT_EQ(candidate_models("all").size(), 6u);
  EXPECT_EQ(candidate_models("stribeck,load-asymmetric,stribeck"),
            (std::vector<K>{K::kStribeck, K::kLoadAsymmetric}));
  EXPECT_THROW(candidate_models("stribeck,"), std::invalid_argument);
  EXPECT_EQ(candidate_models("stribeck"), std::vector<K>{K::kStribeck});
  EXPECT_THROW(candidate_models("magic"), std::invalid_argument);
}

}  // namespace
}  // namespace smc::identify
