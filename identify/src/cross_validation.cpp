#include "smc/identify/cross_validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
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
    fold.fit = fit;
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

double band_coverage(const PredictionBand& band, const FitLog& log, ServoModelKind kind) {
  size_t inside = 0, count = 0;
  for (size_t k = 0; k < log.position_rad.size() && k < band.lower_rad.size(); ++k) {
    if (kind == ServoModelKind::kTransferFunction && log.torque_on[k] < 0.5) continue;
    ++count;
    const double q = log.position_rad[k];
    if (q >= band.lower_rad[k] && q <= band.upper_rad[k]) ++inside;
  }
  return count ? static_cast<double>(inside) / static_cast<double>(count) : 0.0;
}

double residual_quantile(const std::vector<const std::vector<double>*>& residuals,
                         const std::vector<const FitLog*>& logs, ServoModelKind kind,
                         double coverage, double growth_per_rad) {
  std::vector<double> a;
  for (size_t i = 0; i < residuals.size(); ++i) {
    const std::vector<double>& r = *residuals[i];
    const FitLog& l = *logs[i];
    for (size_t k = 0; k < r.size(); ++k) {
      if (kind == ServoModelKind::kTransferFunction && l.torque_on[k] < 0.5) continue;
      const double model = l.position_rad[k] + r[k];
      a.push_back(std::abs(r[k]) / (1.0 + growth_per_rad * std::abs(l.goal_rad[k] - model)));
    }
  }
  if (a.empty()) return 0.0;
  const auto at = static_cast<size_t>(
      std::min<double>(static_cast<double>(a.size() - 1),
                       std::ceil(coverage * static_cast<double>(a.size())) - 1.0));
  std::nth_element(a.begin(), a.begin() + static_cast<long>(at), a.end());
  return a[at];
}

BandCalibration calibrate_band(const std::vector<FitLog>& train, const CvPlan& plan,
                               const CvResult& cv, const ServoFitOptions& options,
                               double coverage) {
  BandCalibration b;
  b.coverage_target = coverage;
  if (cv.folds.empty()) return b;
  auto pooled = [&](long skip, double growth) {
    std::vector<const std::vector<double>*> r;
    std::vector<const FitLog*> logs;
    for (size_t f = 0; f < cv.folds.size(); ++f) {
      if (static_cast<long>(f) == skip) continue;
      for (size_t i = 0; i < cv.folds[f].left_out.size(); ++i) {
        r.push_back(&cv.folds[f].left_out[i].residual_rad);
        logs.push_back(&train[plan.folds[f][i]]);
      }
    }
    return residual_quantile(r, logs, options.model, coverage, growth);
  };
  // The growth c: the narrowest mean width among the grid (each covers `coverage` of the
  // pooled out-of-fold samples by construction).
  double best_width = 1e300;
  for (const double c : {0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0}) {
    const double a = pooled(-1, c);
    double width = 0.0;
    size_t n = 0;
    for (size_t f = 0; f < cv.folds.size(); ++f) {
      for (size_t i = 0; i < cv.folds[f].left_out.size(); ++i) {
        const FitLog& l = train[plan.folds[f][i]];
        const std::vector<double>& r = cv.folds[f].left_out[i].residual_rad;
        for (size_t k = 0; k < r.size(); ++k) {
          width += a * (1.0 + c * std::abs(l.goal_rad[k] - (l.position_rad[k] + r[k])));
          ++n;
        }
      }
    }
    width /= static_cast<double>(std::max<size_t>(1, n));
    if (width < best_width) {
      best_width = width;
      b.model_error_rad = a;
      b.model_error_growth_per_rad = c;
    }
  }
  if (cv.folds.size() < 2) return b;
  double sum = 0.0;
  for (size_t f = 0; f < cv.folds.size(); ++f) {
    ServoFitResult fit = cv.folds[f].fit;
    fit.model_error_rad = pooled(static_cast<long>(f), b.model_error_growth_per_rad);
    fit.model_error_growth_per_rad = b.model_error_growth_per_rad;
    double fold = 0.0;
    for (const size_t i : plan.folds[f]) {
      fold += band_coverage(prediction_band(fit, train[i], options, 40, coverage), train[i],
                            options.model);
    }
    sum += fold / static_cast<double>(plan.folds[f].size());
  }
  b.cv_coverage = sum / static_cast<double>(cv.folds.size());
  return b;
}

}  // namespace smc::identify
