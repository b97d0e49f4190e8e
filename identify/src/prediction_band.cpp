// The prediction band: free rollouts with parameters drawn from the fit's covariance.
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "rollout.h"

namespace smc::identify {

PredictionBand prediction_band(const ServoFitResult& fit, const FitLog& log,
                               const ServoFitOptions& o, int samples, double coverage,
                               std::uint64_t seed) {
  if (samples < 2) throw std::invalid_argument("prediction_band: samples expected >= 2");
  if (!(coverage > 0.0 && coverage < 1.0)) {
    throw std::invalid_argument("prediction_band: coverage expected in (0, 1)");
  }
  const std::vector<double> p = fitted_parameters(fit);
  const std::span<const ParameterSpec> specs = parameter_specs(fit.model);
  const int n = static_cast<int>(p.size());
  const size_t m = log.position_rad.size();
  PredictionBand band;
  band.samples = samples;
  band.coverage = coverage;
  band.model_error_rad = fit.model_error_rad;
  band.model_error_growth_per_rad = fit.model_error_growth_per_rad;
  // Σ = V D Vᵀ (positive semi-definite: fixed parameters have zero rows), a draw is
  // p̂ + V D^½ z.
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(n, n);
  if (fit.covariance.size() == static_cast<size_t>(n * n)) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) cov(i, j) = fit.covariance[static_cast<size_t>(i * n + j)];
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (cov + cov.transpose()));
  const Eigen::MatrixXd root =
      eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::vector<double>> runs;
  runs.reserve(static_cast<size_t>(samples));
  for (int s = 0; s < samples; ++s) {
    Eigen::VectorXd z(n);
    for (int i = 0; i < n; ++i) z[i] = normal(rng);
    const Eigen::VectorXd dp = root * z;
    std::vector<double> q = p;
    for (int i = 0; i < n; ++i) {
      q[static_cast<size_t>(i)] =
          std::clamp(p[static_cast<size_t>(i)] + dp[i], specs[static_cast<size_t>(i)].lower,
                     specs[static_cast<size_t>(i)].upper);
    }
    runs.push_back(detail::rollout(q, fit.model, log, o));
  }
  band.lower_rad.resize(m);
  band.upper_rad.resize(m);
  std::vector<double> column(static_cast<size_t>(samples));
  const double tail = 0.5 * (1.0 - coverage) * (samples - 1);
  auto quantile = [&](double pos) {  // linear interpolation between order statistics
    const auto lo = static_cast<size_t>(std::floor(pos));
    const size_t hi = std::min(column.size() - 1, lo + 1);
    return column[lo] + (pos - static_cast<double>(lo)) * (column[hi] - column[lo]);
  };
  for (size_t k = 0; k < m; ++k) {
    for (size_t s = 0; s < runs.size(); ++s) column[s] = runs[s][k];
    std::sort(column.begin(), column.end());
    band.lower_rad[k] = quantile(tail);
    band.upper_rad[k] = quantile(static_cast<double>(samples - 1) - tail);
  }
  if (fit.model_error_rad > 0.0) {
    const std::vector<double> centre = detail::rollout(p, fit.model, log, o);
    for (size_t k = 0; k < m; ++k) {
      const double w = fit.model_error_rad * (1.0 + fit.model_error_growth_per_rad *
                                                        std::abs(log.goal_rad[k] - centre[k]));
      const double e2 = w * w;
      const double down = std::max(0.0, centre[k] - band.lower_rad[k]);
      const double up = std::max(0.0, band.upper_rad[k] - centre[k]);
      band.lower_rad[k] = centre[k] - std::sqrt(down * down + e2);
      band.upper_rad[k] = centre[k] + std::sqrt(up * up + e2);
    }
  }
  return band;
}

double integrated_autocorrelation_samples(const std::vector<double>& r) {
  const size_t n = r.size();
  if (n < 3) return 1.0;
  double mean = 0.0;
  for (const double x : r) mean += x;
  mean /= static_cast<double>(n);
  double c0 = 0.0;
  for (const double x : r) c0 += (x - mean) * (x - mean);
  if (!(c0 > 0.0)) return 1.0;
  double tau = 1.0;
  for (size_t lag = 1; lag < n; ++lag) {
    double c = 0.0;
    for (size_t k = lag; k < n; ++k) c += (r[k] - mean) * (r[k - lag] - mean);
    const double rho = c / c0;
    if (rho <= 0.0) break;
    tau += 2.0 * rho;
  }
  return std::min(tau, static_cast<double>(n));
}

}  // namespace smc::identify
