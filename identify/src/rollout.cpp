#include "rollout.h"

namespace smc::identify::detail {

std::vector<double> rollout(const std::vector<double>& p, ServoModelKind kind, const FitLog& log,
                            const ServoFitOptions& o) {
  std::vector<double> q(log.position_rad.size());
  if (kind == ServoModelKind::kTransferFunction) {
    rollout_tf<double>(p.data(), log.position_rad[0], log, o, q.data());
  } else {
    rollout_physical<double>(p.data(), log.position_rad[0], log, o, q.data());
  }
  return q;
}

LogScore score(const std::vector<double>& p, ServoModelKind kind, const FitLog& log,
               const ServoFitOptions& o) {
  return score_rollout(rollout(p, kind, log, o), log, kind);
}

}  // namespace smc::identify::detail

namespace smc::identify {

LogScore score_rollout(const std::vector<double>& q, const FitLog& log, ServoModelKind kind) {
  LogScore s;
  s.name = log.name;
  std::vector<double> r;
  double on_sum = 0.0;
  size_t on_count = 0;
  for (size_t k = 0; k < q.size() && k < log.position_rad.size(); ++k) {
    const double e = q[k] - log.position_rad[k];
    if (log.torque_on[k] >= 0.5) {
      on_sum += std::abs(e);
      ++on_count;
    } else if (kind == ServoModelKind::kTransferFunction) {
      continue;
    }
    r.push_back(e);
  }
  s.torque_on_mae_rad = on_count ? on_sum / static_cast<double>(on_count) : 0.0;
  if (r.empty()) return s;
  double abs_sum = 0.0, sq = 0.0, mean = 0.0;
  for (const double x : r) {
    abs_sum += std::abs(x);
    sq += x * x;
    mean += x;
  }
  const double m = static_cast<double>(r.size());
  mean /= m;
  s.mae_rad = abs_sum / m;
  s.rms_rad = std::sqrt(sq / m);
  double num = 0.0, den = 0.0;
  for (size_t k = 0; k < r.size(); ++k) {
    den += (r[k] - mean) * (r[k] - mean);
    if (k > 0) num += (r[k] - mean) * (r[k - 1] - mean);
  }
  s.lag1_autocorrelation = den > 0.0 ? num / den : 0.0;
  return s;
}

}  // namespace smc::identify
