// The whole-arm sandwich's leverage adjustment (identify/src/leverage_adjusted_score.h) against
// what it is defined by: the residual-space form J_gᵀ (I − H_gg)^(−1/2) r_g, and its one
// property, a meat whose expectation for independent errors is the information itself.
#include "leverage_adjusted_score.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace smc::identify {
namespace {

// A linear least-squares problem of `clusters` clusters of `rows` rows and `k` columns, the
// last cluster's rows `far` times larger (the few residuals that inform a direction most).
struct Design {
  Eigen::MatrixXd j;  // (clusters·rows) × k
  int clusters, rows;
  Eigen::MatrixXd cluster(int g) const { return j.middleRows(g * rows, rows); }
};

Design make_design(int clusters, int rows, int k, double far, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Design d{Eigen::MatrixXd(clusters * rows, k), clusters, rows};
  for (int r = 0; r < d.j.rows(); ++r) {
    for (int c = 0; c < k; ++c) d.j(r, c) = normal(rng) * (r >= (clusters - 1) * rows ? far : 1.0);
  }
  return d;
}

// The cluster's (I − H_gg)^(−1/2) in the residuals' space, H_gg = J_g A⁻¹ J_gᵀ.
Eigen::MatrixXd residual_space_factor(const Eigen::MatrixXd& jg, const Eigen::MatrixXd& a) {
  const Eigen::MatrixXd h = jg * a.inverse() * jg.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e(
      Eigen::MatrixXd::Identity(h.rows(), h.cols()) - h);
  return e.eigenvectors() * e.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() *
         e.eigenvectors().transpose();
}

TEST(LeverageAdjustedScore, IsTheResidualSpaceFormInTheParametersSpace) {
  const Design d = make_design(6, 8, 4, 3.0, 1);
  const Eigen::MatrixXd a = d.j.transpose() * d.j;
  LeverageAdjustedScore adjusted(a);
  std::mt19937 rng(2);
  std::normal_distribution<double> normal(0.0, 1.0);
  double largest = 0.0;
  for (int g = 0; g < d.clusters; ++g) {
    const Eigen::MatrixXd jg = d.cluster(g);
    Eigen::VectorXd r(d.rows);
    for (int i = 0; i < d.rows; ++i) r[i] = normal(rng);
    const Eigen::VectorXd direct = jg.transpose() * residual_space_factor(jg, a) * r;
    const Eigen::VectorXd via = adjusted.adjust(jg.transpose() * jg, jg.transpose() * r);
    EXPECT_LT((via - direct).norm(), 1e-10 * direct.norm()) << "cluster " << g;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> h(jg * a.inverse() * jg.transpose());
    largest = std::max(largest, h.eigenvalues().maxCoeff());
  }
  EXPECT_NEAR(adjusted.largest_leverage(), largest, 1e-12);
  EXPECT_GT(largest, 0.5);  // the far cluster: the case the adjustment is for
}

TEST(LeverageAdjustedScore, MakesTheMeatUnbiasedForIndependentErrors) {
  // For independent errors of variance σ² the fitted residuals have covariance σ² (I − H): the
  // expected meat Σ_g T_g J_gᵀ σ² (I − H)_gg J_g T_gᵀ, T_g the adjustment as a matrix (its
  // columns the adjusted unit scores), must be σ² A; without it it is σ² (A − Σ I_g A⁻¹ I_g).
  const Design d = make_design(12, 5, 4, 4.0, 3);
  const Eigen::MatrixXd a = d.j.transpose() * d.j;
  const Eigen::MatrixXd hat = d.j * a.inverse() * d.j.transpose();
  const Eigen::MatrixXd residual_cov =
      Eigen::MatrixXd::Identity(hat.rows(), hat.cols()) - hat;  // σ² = 1
  LeverageAdjustedScore adjusted(a);
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(4, 4), raw = meat;
  for (int g = 0; g < d.clusters; ++g) {
    const Eigen::MatrixXd jg = d.cluster(g);
    const Eigen::MatrixXd ig = jg.transpose() * jg;
    Eigen::MatrixXd t(4, 4);
    for (int c = 0; c < 4; ++c) t.col(c) = adjusted.adjust(ig, Eigen::VectorXd::Unit(4, c));
    const Eigen::MatrixXd score_cov =
        jg.transpose() * residual_cov.block(g * d.rows, g * d.rows, d.rows, d.rows) * jg;
    meat += t * score_cov * t.transpose();
    raw += score_cov;
  }
  EXPECT_LT((meat - a).norm(), 1e-9 * a.norm());
  // The sandwich without it understates the variance of some parameter by more than 20%.
  const Eigen::MatrixXd ai = a.inverse();
  const Eigen::VectorXd raw_var = (ai * raw * ai).diagonal(), true_var = ai.diagonal();
  EXPECT_LT((raw_var.array() / true_var.array()).minCoeff(), 0.8);
}

TEST(LeverageAdjustedScore, DoesNotDependOnTheParametersUnits) {
  // The same design with its columns in units 1e-4 to 1e5 times the first's (A's condition
  // number about 1e18, as kg·m² against seconds): the adjusted score is the unscaled one in
  // those units, S g̃ (J' = J S, so J'ᵀ (I − H)^(−1/2) r = S Jᵀ (I − H)^(−1/2) r; H is the
  // same), to 1e-9 of each component.
  const Design d = make_design(6, 8, 4, 3.0, 7);
  const Eigen::Vector4d s(1e-4, 1.0, 1e3, 1e5);
  const Eigen::MatrixXd js = d.j * s.asDiagonal();
  LeverageAdjustedScore plain(d.j.transpose() * d.j), scaled(js.transpose() * js);
  for (int g = 0; g < d.clusters; ++g) {
    const Eigen::MatrixXd jg = d.cluster(g), jsg = js.middleRows(g * d.rows, d.rows);
    const Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(d.rows, -1.0, 1.0);
    const Eigen::VectorXd expected =
        s.asDiagonal() * plain.adjust(jg.transpose() * jg, jg.transpose() * r);
    const Eigen::VectorXd got = scaled.adjust(jsg.transpose() * jsg, jsg.transpose() * r);
    for (int c = 0; c < 4; ++c)
      EXPECT_NEAR(got[c], expected[c], 1e-9 * std::abs(expected[c]))
          << "cluster " << g << " column " << c;
  }
  EXPECT_NEAR(scaled.largest_leverage(), plain.largest_leverage(), 1e-9);
}

TEST(LeverageAdjustedScore, LeavesOutWhatTheInformationDoesNotInform) {
  // A direction no cluster informs (the fourth column zero) has no root and no score.
  Design d = make_design(4, 6, 4, 1.0, 5);
  d.j.col(3).setZero();
  LeverageAdjustedScore adjusted(d.j.transpose() * d.j);
  const Eigen::MatrixXd jg = d.cluster(0);
  const Eigen::VectorXd s =
      adjusted.adjust(jg.transpose() * jg, jg.transpose() * Eigen::VectorXd::Ones(d.rows));
  EXPECT_TRUE(s.allFinite());
  EXPECT_NEAR(s[3], 0.0, 1e-12 * s.norm());
}

}  // namespace
}  // namespace smc::identify
