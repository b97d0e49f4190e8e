#include "smc/identify/identify_run.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "smc/identify/model_selection.h"

namespace smc::identify {

std::string IdentifyCandidate::label() const {
  std::string s = model_name(options.model);
  if (segment_s > 0.0) s += fmt::format(", {:g} s segments", segment_s);
  if (options.robust_loss) s += ", Huber";
  return s;
}

IdentifyRunResult run_identification(const std::vector<FitLog>& train,
                                     const std::vector<FitLog>& holdout,
                                     const IdentifyRunOptions& options,
                                     const IdentifyProgress& progress) {
  if (options.models.empty() || options.segments_s.empty() || options.robust_losses.empty())
    throw std::invalid_argument("run_identification: no candidate");
  IdentifyRunResult r;
  const CvPlan plan = plan_cross_validation(train);
  bool transfer_function = false;
  for (const ServoModelKind m : options.models) {
    transfer_function = transfer_function || m == ServoModelKind::kTransferFunction;
    for (const double segment_s : options.segments_s) {
      // The transfer function resets its state at every torque-on segment: segments and
      // losses are tried for the physical models only.
      if (m == ServoModelKind::kTransferFunction && segment_s != options.segments_s.front())
        continue;
      for (const bool robust : options.robust_losses) {
        if (m == ServoModelKind::kTransferFunction && robust != options.robust_losses.front())
          continue;
        IdentifyCandidate c;
        c.options = options.fit;
        c.options.model = m;
        c.options.robust_loss = robust;
        c.segment_s = segment_s;
        if (progress) progress(c, nullptr);
        c.cv = cross_validate(train, plan, c.options, segment_s);
        c.fit = fit_servo_segmented(train, {}, c.options, segment_s);
        if (progress) progress(c, &c.fit);
        r.candidates.push_back(std::move(c));
      }
    }
  }
  std::vector<double> keys;
  const bool cv = !plan.folds.empty();
  r.selected_by =
      std::string(cv ? "cv" : "train") + (transfer_function ? "_torque_on" : "") + "_mae_rad";
  for (const IdentifyCandidate& c : r.candidates) {
    if (cv) {
      keys.push_back(transfer_function ? c.cv.torque_on_mae_rad : c.cv.mae_rad);
    } else {
      keys.push_back(transfer_function ? c.fit.train_torque_on_mae_rad : c.fit.train_mae_rad);
    }
  }
  r.chosen = select_model(keys);
  // Everything is chosen: the held-out logs are scored now, once, with the kept fit.
  IdentifyCandidate& best = r.candidates[r.chosen];
  // The jackknife over the folds: each fold's fit is the fit without that fold's logs.
  const size_t groups = best.cv.folds.size();
  if (groups >= 2) {
    for (Estimate& e : best.fit.parameters) {
      std::vector<double> v;
      for (const CvFold& f : best.cv.folds) v.push_back(f.fit.parameter(e.name).value);
      double mean = 0.0;
      for (const double x : v) mean += x;
      mean /= static_cast<double>(groups);
      double ss = 0.0;
      for (const double x : v) ss += (x - mean) * (x - mean);
      e.cv_stddev = std::sqrt(static_cast<double>(groups - 1) / static_cast<double>(groups) * ss);
    }
  }
  r.band = calibrate_band(train, plan, best.cv, best.options);
  best.fit.model_error_rad = r.band.model_error_rad;
  best.fit.model_error_growth_per_rad = r.band.model_error_growth_per_rad;
  best.fit.holdout = score_logs(best.fit, holdout, best.options);
  update_means(best.fit);
  if (!holdout.empty()) {
    double inside = 0.0;
    for (const FitLog& l : holdout) {
      inside += band_coverage(prediction_band(best.fit, l, best.options), l, best.fit.model);
    }
    r.band_holdout_coverage = inside / static_cast<double>(holdout.size());
  }
  if (best.fit.model != ServoModelKind::kTransferFunction) {
    r.stiffness = stiffness_table(best.fit, train, best.options);
    r.bound = friction_bound(best.fit, train, best.options, options.coverage);
  }
  return r;
}

}  // namespace smc::identify
