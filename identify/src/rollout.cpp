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
  const std::vector<double> q = rollout(p, kind, log, o);
  LogScore s;
  s.name = log.name;
  std::vector<double> r;
  for (size_t k = 0; k < q.size(); ++k) {
    if (kind == ServoModelKind::kTransferFunction && log.torque_on[k] < 0.5) continue;
    r.push_back(q[k] - log.position_rad[k]);
  }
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

}  // namespace smc::identify::detail
