// The leverage-adjusted score of a cluster-robust sandwich (CR2: Bell and McCaffrey's bias
// reduction of the cluster-robust covariance, in the parameters' space).
//
// A least-squares fit's residuals r = (I − H) e are its errors e with what the parameters
// absorbed taken out, H = J A⁺ Jᵀ the hat matrix, A the Gauss–Newton information. A sandwich
// A⁺ (Σ_g J_gᵀ r_g r_gᵀ J_g) A⁺ over clusters g of residuals therefore understates the spread
// along directions that few clusters inform: there the fit follows the cluster's errors and
// leaves little in its residuals (a cluster's leverage h near 1). CR2 scales each cluster's
// residuals by (I − H_gg)^(−1/2), which makes the meat exactly unbiased for independent errors
// of one variance (covariance σ² I) and reduces the bias for errors that vary, or are
// correlated within a cluster, as the sandwich allows. With the cluster's information
// I_g = J_gᵀ J_g and score g = J_gᵀ r_g, the adjusted score is
//   J_gᵀ (I − H_gg)^(−1/2) r_g = A^(1/2) (I − M_g)^(−1/2) A^(−1/2) g,   M_g = A^(−1/2) I_g
//   A^(−1/2),
// a K × K computation however many residuals the cluster has (M_g's eigenvalues are the
// cluster's leverages, in 0..1). It is computed for the parameters scaled to unit diagonal
// information (D A D, D = diag(A)^(−1/2), mapped back exactly: the leverages do not depend on
// the parameters' units, and the whole arm's span kg·m² to seconds). Directions the scaled A
// does not inform (eigenvalues below 1e-12 of the largest) are left out, as the sandwich's
// pseudo-inverse leaves them out.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace smc::identify {

class LeverageAdjustedScore {
 public:
  // `information`: the bread's A (the logs' JᵀJ plus the priors'), symmetric positive
  // semi-definite.
  explicit LeverageAdjustedScore(const Eigen::MatrixXd& information) : scale_(information.rows()) {
    for (Eigen::Index i = 0; i < scale_.size(); ++i) {
      const double d = information(i, i);
      scale_[i] = d > 0.0 ? 1.0 / std::sqrt(d) : 1.0;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e(scale_.asDiagonal() * information *
                                                           scale_.asDiagonal());
    const double largest = e.eigenvalues().maxCoeff();
    Eigen::VectorXd root = Eigen::VectorXd::Zero(information.rows()), inverse_root = root;
    for (Eigen::Index i = 0; i < root.size(); ++i) {
      const double l = e.eigenvalues()[i];
      if (l > 1e-12 * largest) {
        root[i] = std::sqrt(l);
        inverse_root[i] = 1.0 / root[i];
      }
    }
    root_ = e.eigenvectors() * root.asDiagonal() * e.eigenvectors().transpose();
    inverse_root_ = e.eigenvectors() * inverse_root.asDiagonal() * e.eigenvectors().transpose();
  }

  // The cluster's adjusted score from its information I_g and score g. A leverage is taken at
  // most 1 − 1e-9 (a cluster that alone informs a direction has no residual left along it;
  // the initial positions, which a log's first window sets, reach 0.9999).
  Eigen::VectorXd adjust(const Eigen::MatrixXd& cluster_information, const Eigen::VectorXd& score) {
    const Eigen::MatrixXd scaled = scale_.asDiagonal() * cluster_information * scale_.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e(inverse_root_ * scaled * inverse_root_);
    Eigen::VectorXd f(e.eigenvalues().size());
    for (Eigen::Index i = 0; i < f.size(); ++i) {
      const double h = std::clamp(e.eigenvalues()[i], 0.0, 1.0 - 1e-9);
      largest_leverage_ = std::max(largest_leverage_, h);
      f[i] = 1.0 / std::sqrt(1.0 - h);
    }
    const Eigen::VectorXd scaled_score = scale_.asDiagonal() * score;
    const Eigen::VectorXd adjusted =
        root_ * (e.eigenvectors() * (f.asDiagonal() * (e.eigenvectors().transpose() *
                                                       (inverse_root_ * scaled_score))));
    return scale_.cwiseInverse().asDiagonal() * adjusted;
  }

  // The largest leverage of any cluster adjusted so far.
  double largest_leverage() const { return largest_leverage_; }

 private:
  Eigen::VectorXd scale_;                // D: diag(A)^(−1/2), 1 where A's diagonal is 0
  Eigen::MatrixXd root_, inverse_root_;  // of D A D
  double largest_leverage_ = 0.0;
};

}  // namespace smc::identify
