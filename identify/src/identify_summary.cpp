#include "smc/identify/identify_summary.h"

#include <nlohmann/json.hpp>

namespace smc::identify {
namespace {

nlohmann::json log_json(const ScoredLog& s) {
  return {{"name", s.name},
          {"role", s.role},
          {"mae_rad", s.mae_rad},
          {"rms_rad", s.rms_rad},
          {"residual_lag1_autocorrelation", s.residual_lag1_autocorrelation}};
}

ScoredLog log_from_json(const nlohmann::json& j) {
  ScoredLog s;
  s.name = j.at("name").get<std::string>();
  s.role = j.at("role").get<std::string>();
  s.mae_rad = j.at("mae_rad").get<double>();
  s.residual_lag1_autocorrelation = j.value("residual_lag1_autocorrelation", 0.0);
  s.rms_rad = j.value("rms_rad", 0.0);
  return s;
}

nlohmann::json parameters_json(const std::vector<Estimate>& parameters) {
  nlohmann::json j;
  for (const Estimate& e : parameters) {
    if (e.at_bound.empty()) {
      j[e.name] = {{"value", e.value}, {"stddev", e.stddev}, {"unit", e.unit}};
    } else {
      j[e.name] = {{"value", e.value}, {"at_bound", e.at_bound}, {"unit", e.unit}};
    }
    if (e.cv_stddev > 0.0) j[e.name]["cv_stddev"] = e.cv_stddev;
  }
  return j;
}

std::vector<Estimate> parameters_from_json(const nlohmann::json& j) {
  std::vector<Estimate> out;
  for (const auto& [name, p] : j.items()) {
    out.push_back({name, p.value("unit", std::string()), p.at("value").get<double>(),
                   p.value("stddev", 0.0), p.value("at_bound", std::string()),
                   p.value("cv_stddev", 0.0)});
  }
  return out;
}

// The chosen candidate's keys at the top level of the summary.
const char* const kChosenKeys[] = {"model",     "label",      "train_mae_rad", "holdout_mae_rad",
                                   "cv_scheme", "cv_mae_rad", "cv_folds",      "fit_time_s",
                                   "per_log",   "parameters"};

nlohmann::json fold_json(const CvFoldSummary& f) {
  nlohmann::json j = {{"label", f.label},
                      {"mae_rad", f.mae_rad},
                      {"torque_on_mae_rad", f.torque_on_mae_rad},
                      {"train_mae_rad", f.train_mae_rad},
                      {"logs", nlohmann::json::array()}};
  for (size_t i = 0; i < f.logs.size(); ++i) {
    j["logs"].push_back({{"name", f.logs[i].name},
                         {"mae_rad", f.logs[i].mae_rad},
                         {"torque_on_mae_rad", f.logs_torque_on_mae_rad.at(i)}});
  }
  return j;
}

CvFoldSummary fold_from_json(const nlohmann::json& j) {
  CvFoldSummary f;
  f.label = j.at("label").get<std::string>();
  f.mae_rad = j.at("mae_rad").get<double>();
  f.torque_on_mae_rad = j.value("torque_on_mae_rad", 0.0);
  f.train_mae_rad = j.value("train_mae_rad", 0.0);
  if (j.contains("logs")) {
    for (const auto& l : j.at("logs")) {
      f.logs.push_back(
          {l.at("name").get<std::string>(), "cv", l.at("mae_rad").get<double>(), 0.0, 0.0});
      f.logs_torque_on_mae_rad.push_back(l.value("torque_on_mae_rad", 0.0));
    }
  }
  return f;
}

}  // namespace

ModelFitSummary summarize_candidate(const IdentifyCandidate& c, bool scored_holdout) {
  const ServoFitResult& fit = c.fit;
  ModelFitSummary s;
  s.model = model_name(fit.model);
  s.label = c.label();
  s.segment_s = c.segment_s;
  s.loss = c.options.robust_loss ? "huber" : "squares";
  s.train_mae_rad = fit.train_mae_rad;
  s.train_torque_on_mae_rad = fit.train_torque_on_mae_rad;
  s.scored_holdout = scored_holdout;
  if (scored_holdout) {
    s.holdout_mae_rad = fit.holdout_mae_rad;
    s.holdout_torque_on_mae_rad = fit.holdout_torque_on_mae_rad;
  }
  s.cv_scheme = c.cv.scheme;
  s.cv_mae_rad = c.cv.mae_rad;
  s.cv_torque_on_mae_rad = c.cv.torque_on_mae_rad;
  for (const CvFold& f : c.cv.folds) {
    CvFoldSummary fs{f.label, f.mae_rad, f.torque_on_mae_rad, f.train_mae_rad, {}, {}};
    for (const CvLogScore& l : f.left_out) {
      fs.logs.push_back({l.score.name, "cv", l.score.mae_rad, 0.0, 0.0});
      fs.logs_torque_on_mae_rad.push_back(l.score.torque_on_mae_rad);
    }
    s.cv_folds.push_back(std::move(fs));
  }
  s.fit_time_s = fit.fit_time_s;
  s.iterations = fit.iterations;
  s.cost = fit.cost;
  for (const LogScore& l : fit.train) {
    s.per_log.push_back({l.name, "train", l.mae_rad, l.lag1_autocorrelation, l.rms_rad});
  }
  if (scored_holdout) {
    for (const LogScore& l : fit.holdout) {
      s.per_log.push_back({l.name, "holdout", l.mae_rad, l.lag1_autocorrelation, l.rms_rad});
    }
  }
  s.parameters = fit.parameters;
  return s;
}

IdentificationFile make_identification_file(const IdentifyRunResult& run, const std::string& joint,
                                            const std::string& logs_hash, const std::string& tool) {
  IdentificationFile file =
      make_identification_file(run.best(), joint, run.stiffness, run.bound, logs_hash, tool);
  const IdentifyCandidate& chosen = run.candidates[run.chosen];
  file.cv_scheme = chosen.cv.scheme;
  file.cv_mae_rad = chosen.cv.mae_rad;
  if (chosen.cv.available()) {
    file.prediction_band = PredictionBandSummary{run.band.coverage_target, run.band.model_error_rad,
                                                 run.band.model_error_growth_per_rad,
                                                 run.band.cv_coverage, run.band_holdout_coverage};
  }
  return file;
}

IdentifySummary make_identify_summary(const IdentifyRunResult& run, const IdentificationFile& file,
                                      const std::string& out_dir) {
  IdentifySummary s;
  for (size_t i = 0; i < run.candidates.size(); ++i)
    s.models.push_back(summarize_candidate(run.candidates[i], i == run.chosen));
  s.chosen = s.models.at(run.chosen);
  s.selected_by = run.selected_by;
  s.logs_hash = file.logs_hash;
  s.out = out_dir;
  if (file.derived) {
    s.stiffness_nm_per_rad = file.derived->stiffness_nm_per_rad;
    s.back_emf_damping_nm_s_per_rad = file.derived->back_emf_damping_nm_s_per_rad;
  }
  s.friction_bound = file.friction_bound;
  s.prediction_band = file.prediction_band;
  s.covariance_inflation = file.covariance_inflation;
  return s;
}

void to_json(nlohmann::json& j, const ModelFitSummary& s) {
  j = nlohmann::json::object();
  j["model"] = s.model;
  j["label"] = s.label;
  j["segment_s"] = s.segment_s;
  j["loss"] = s.loss;
  j["train_mae_rad"] = s.train_mae_rad;
  j["train_torque_on_mae_rad"] = s.train_torque_on_mae_rad;
  if (s.scored_holdout) {
    j["holdout_mae_rad"] = s.holdout_mae_rad;
    j["holdout_torque_on_mae_rad"] = s.holdout_torque_on_mae_rad;
  }
  j["cv_scheme"] = s.cv_scheme;
  if (s.cv_scheme != "none") {
    j["cv_mae_rad"] = s.cv_mae_rad;
    j["cv_torque_on_mae_rad"] = s.cv_torque_on_mae_rad;
    j["cv_folds"] = nlohmann::json::array();
    for (const CvFoldSummary& f : s.cv_folds) j["cv_folds"].push_back(fold_json(f));
  }
  j["fit_time_s"] = s.fit_time_s;
  j["iterations"] = s.iterations;
  j["cost"] = s.cost;
  for (const ScoredLog& l : s.per_log) j["per_log"].push_back(log_json(l));
  j["parameters"] = parameters_json(s.parameters);
}

void from_json(const nlohmann::json& j, ModelFitSummary& s) {
  s = ModelFitSummary{};
  s.model = j.at("model").get<std::string>();
  s.label = j.value("label", s.model);
  s.segment_s = j.value("segment_s", 0.0);
  s.loss = j.value("loss", std::string("squares"));
  s.train_mae_rad = j.value("train_mae_rad", 0.0);
  s.train_torque_on_mae_rad = j.value("train_torque_on_mae_rad", 0.0);
  s.scored_holdout = j.contains("holdout_mae_rad");
  s.holdout_mae_rad = j.value("holdout_mae_rad", 0.0);
  s.holdout_torque_on_mae_rad = j.value("holdout_torque_on_mae_rad", 0.0);
  s.cv_scheme = j.value("cv_scheme", std::string("none"));
  s.cv_mae_rad = j.value("cv_mae_rad", 0.0);
  s.cv_torque_on_mae_rad = j.value("cv_torque_on_mae_rad", 0.0);
  if (j.contains("cv_folds")) {
    for (const auto& f : j.at("cv_folds")) s.cv_folds.push_back(fold_from_json(f));
  }
  s.fit_time_s = j.value("fit_time_s", 0.0);
  s.iterations = j.value("iterations", 0);
  s.cost = j.value("cost", 0.0);
  if (j.contains("per_log")) {
    for (const auto& l : j.at("per_log")) s.per_log.push_back(log_from_json(l));
  }
  if (j.contains("parameters")) s.parameters = parameters_from_json(j.at("parameters"));
}

void to_json(nlohmann::json& j, const IdentifySummary& s) {
  j = nlohmann::json::object();
  j["logs_hash"] = s.logs_hash;
  for (const ModelFitSummary& m : s.models) j["models"].push_back(m);
  const nlohmann::json chosen = s.chosen;
  for (const char* k : kChosenKeys) {
    if (chosen.contains(k)) j[k] = chosen[k];
  }
  j["selected_by"] = s.selected_by;
  j["out"] = s.out;
  for (const StiffnessEntry& k : s.stiffness_nm_per_rad) {
    j["stiffness_nm_per_rad"].push_back(
        {{"kp", k.kp}, {"value", k.value_nm_per_rad}, {"stddev", k.stddev_nm_per_rad}});
  }
  if (const auto& b = s.back_emf_damping_nm_s_per_rad) {
    j["back_emf_damping_nm_s_per_rad"] = {{"value", b->value}, {"stddev", b->stddev}};
  }
  j["covariance_inflation"] = s.covariance_inflation;
  if (const auto& b = s.prediction_band) {
    j["prediction_band"] = {{"coverage_target", b->coverage_target},
                            {"model_error_rad", b->model_error_rad},
                            {"model_error_growth_per_rad", b->model_error_growth_per_rad},
                            {"cv_coverage", b->cv_coverage},
                            {"holdout_coverage", b->holdout_coverage}};
  }
  if (const auto& f = s.friction_bound) {
    j["friction_bound"] = {{"v0_nm", f->v0_nm},
                           {"v1_nm_per_rad", f->v1_nm_per_rad},
                           {"v2_nm_s2_per_rad2", f->v2_nm_s2_per_rad2},
                           {"coverage_achieved", f->coverage_achieved}};
  }
}

void from_json(const nlohmann::json& j, IdentifySummary& s) {
  s = IdentifySummary{};
  s.logs_hash = j.value("logs_hash", std::string());
  s.out = j.value("out", std::string());
  if (j.contains("models")) {
    for (const auto& m : j.at("models")) s.models.push_back(m.get<ModelFitSummary>());
  }
  s.selected_by = j.value("selected_by", std::string());
  s.chosen = j.get<ModelFitSummary>();
  for (const ModelFitSummary& m : s.models) {  // the rest is not repeated on top
    if (m.label == s.chosen.label) s.chosen = m;
  }
  if (j.contains("stiffness_nm_per_rad")) {
    for (const auto& k : j.at("stiffness_nm_per_rad")) {
      StiffnessEntry e;
      e.kp = k.at("kp").get<double>();
      e.value_nm_per_rad = k.at("value").get<double>();
      e.stddev_nm_per_rad = k.value("stddev", 0.0);
      s.stiffness_nm_per_rad.push_back(e);
    }
  }
  if (j.contains("back_emf_damping_nm_s_per_rad")) {
    const auto& b = j.at("back_emf_damping_nm_s_per_rad");
    s.back_emf_damping_nm_s_per_rad =
        ValueWithStddev{b.at("value").get<double>(), b.value("stddev", 0.0)};
  }
  s.covariance_inflation = j.value("covariance_inflation", 1.0);
  if (j.contains("prediction_band")) {
    const auto& b = j.at("prediction_band");
    PredictionBandSummary pb;
    pb.coverage_target = b.value("coverage_target", 0.95);
    pb.model_error_rad = b.value("model_error_rad", 0.0);
    pb.model_error_growth_per_rad = b.value("model_error_growth_per_rad", 0.0);
    pb.cv_coverage = b.value("cv_coverage", 0.0);
    pb.holdout_coverage = b.value("holdout_coverage", -1.0);
    s.prediction_band = pb;
  }
  if (j.contains("friction_bound")) {
    const auto& f = j.at("friction_bound");
    FrictionBound fb;
    fb.v0_nm = f.at("v0_nm").get<double>();
    fb.v1_nm_per_rad = f.at("v1_nm_per_rad").get<double>();
    fb.v2_nm_s2_per_rad2 = f.at("v2_nm_s2_per_rad2").get<double>();
    fb.coverage_achieved = f.value("coverage_achieved", 0.0);
    s.friction_bound = fb;
  }
}

}  // namespace smc::identify
