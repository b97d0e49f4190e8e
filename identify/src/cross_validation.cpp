#include "smc/identify/cross_validation.h"

#include <fmt/format.h>

#include <filesystem>
#include <map>

namespace smc::identify {

CvPlan plan_cross_validation(const std::vector<FitLog>& train) {
  CvPlan plan;
  std::map<double, std::vector<size_t>> by_gain;
  for (size_t i = 0; i < train.size(); ++i) by_gain[train[i].kp].push_back(i);
  if (by_gain.size() >= 2) {
    plan.scheme = "leave-one-gain-out";
    for (const auto& [kp, logs] : by_gain) {
      plan.folds.push_back(logs);
      plan.labels.push_back(fmt::format("kp {}", kp));
    }
  } else if (train.size() >= 2) {
    plan.scheme = "leave-one-log-out";
    for (size_t i = 0; i < train.size(); ++i) {
      plan.folds.push_back({i});
      plan.labels.push_back(std::filesystem::path(train[i].name).filename().string());
    }
  }
  return plan;
}

CvResult cross_validate(const std::vector<FitLog>& train, const CvPlan& plan,
                        const ServoFitOptions& options, double segment_s) {
  CvResult cv;
  cv.scheme = plan.scheme;
  double sum = 0.0, on_sum = 0.0;
  size_t count = 0;
  for (size_t f = 0; f < plan.folds.size(); ++f) {
    const std::vector<size_t>& out = plan.folds[f];
    std::vector<FitLog> fit_logs, left_out;
    for (size_t i = 0; i < train.size(); ++i) {
      const bool leave = std::find(out.begin(), out.end(), i) != out.end();
      (leave ? left_out : fit_logs).push_back(train[i]);
    }
    const ServoFitResult fit = fit_servo_segmented(fit_logs, {}, options, segment_s);
    CvFold fold;
    fold.label = plan.labels[f];
    fold.train_mae_rad = fit.train_mae_rad;
    for (const FitLog& l : left_out) {
      CvLogScore s;
      const std::vector<double> q = simulate_fit(fit, l, options);
      s.score = score_rollout(q, l, fit.model);
      s.residual_rad.resize(q.size());
      for (size_t k = 0; k < q.size(); ++k) s.residual_rad[k] = q[k] - l.position_rad[k];
      fold.mae_rad += s.score.mae_rad;
      fold.torque_on_mae_rad += s.score.torque_on_mae_rad;
      sum += s.score.mae_rad;
      on_sum += s.score.torque_on_mae_rad;
      ++count;
      fold.left_out.push_back(std::move(s));
    }
    const double n = static_cast<double>(fold.left_out.size());
    fold.mae_rad /= n;
    fold.torque_on_mae_rad /= n;
    cv.folds.push_back(std::move(fold));
  }
  if (count > 0) {
    cv.mae_rad = sum / static_cast<double>(count);
    cv.torque_on_mae_rad = on_sum / static_cast<double>(count);
  }
  return cv;
}

}  // namespace smc::identify
