#include "smc/identify/identify_run.h"

#include "smc/identify/model_selection.h"

namespace smc::identify {

IdentifyRunResult run_identification(const std::vector<FitLog>& train,
                                     const std::vector<FitLog>& holdout,
                                     const IdentifyRunOptions& options,
                                     const IdentifyProgress& progress) {
  IdentifyRunResult r;
  for (const ServoModelKind m : options.models) {
    ServoFitOptions o = options.fit;
    o.model = m;
    if (progress) progress(m, nullptr);
    r.fits.push_back(fit_servo_segmented(train, holdout, o, options.segment_s));
    r.options.push_back(o);
    if (progress) progress(m, &r.fits.back());
  }
  r.chosen = select_model(r.fits);
  if (r.best().model != ServoModelKind::kTransferFunction) {
    r.stiffness = stiffness_table(r.best(), train, r.best_options());
    r.bound = friction_bound(r.best(), train, r.best_options(), options.coverage);
  }
  return r;
}

}  // namespace smc::identify
