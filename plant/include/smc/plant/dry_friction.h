// The coupled dry friction of an arm over one time step (SPEC §2 static band), templated on
// the scalar: the plant solves it in double, the whole-arm identification with ceres::Jet
// (the active set is chosen on the values, the impulses carry the derivatives).
#pragma once

#include <Eigen/Cholesky>
#include <array>
#include <cmath>

#include "smc/plant/types.h"

namespace smc::plant {

// Maximal-dissipation dry friction over one step: impulses p with |p_i| <= limit_i minimising
// ½ pᵀ A p + pᵀ v_free, A the inverse mass matrix (a small convex QP). At the optimum
// v = v_free + A p is zero where |p_i| < limit_i (the joint sticks) and opposes p_i where p_i is
// at its bound (the joint slides against full friction). Solved by an active-set method: every
// joint starts sticking; the worst joint whose sticking impulse exceeds its bound slides at the
// bound; a sliding joint whose velocity would reverse sticks again. Each pass is one small LDLT
// solve; it ends in one or two passes in practice. `stuck` says which joints end at rest.
template <typename T>
void solve_dry_friction(const JointMatrix<T>& a, const JointVector<T>& v_free,
                        const JointVector<T>& limit, JointVector<T>& impulse,
                        Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, kMaxJoints, 1>& stuck) {
  using std::abs;
  using std::copysign;
  const int n = static_cast<int>(v_free.size());
  impulse.setZero(n);
  stuck.resize(n);
  for (int i = 0; i < n; ++i) stuck[i] = limit[i] > T(0.0);
  std::array<int, kMaxJoints> index{};
  for (int pass = 0; pass < 3 * n + 1; ++pass) {
    int n_stuck = 0;
    for (int i = 0; i < n; ++i) {
      if (stuck[i]) index[static_cast<size_t>(n_stuck++)] = i;
    }
    if (n_stuck > 0) {
      // A_SS p_S = −(v_free_S + A_SC p_C): the sticking joints end the step at rest.
      JointMatrix<T> a_ss(n_stuck, n_stuck);
      JointVector<T> rhs(n_stuck);
      for (int r = 0; r < n_stuck; ++r) {
        const int ir = index[static_cast<size_t>(r)];
        T sum = v_free[ir];
        for (int c = 0; c < n; ++c) {
          if (!stuck[c]) sum += a(ir, c) * impulse[c];
        }
        rhs[r] = -sum;
        for (int c = 0; c < n_stuck; ++c) a_ss(r, c) = a(ir, index[static_cast<size_t>(c)]);
      }
      const JointVector<T> p = a_ss.ldlt().solve(rhs);
      for (int r = 0; r < n_stuck; ++r) impulse[index[static_cast<size_t>(r)]] = p[r];
    }
    // The sticking joint that most exceeds its friction bound slides at the bound instead.
    int worst = -1;
    T excess = T(0.0);
    for (int i = 0; i < n; ++i) {
      if (stuck[i] && abs(impulse[i]) - limit[i] > excess) {
        excess = abs(impulse[i]) - limit[i];
        worst = i;
      }
    }
    if (worst >= 0) {
      stuck[worst] = false;
      impulse[worst] = copysign(limit[worst], impulse[worst]);
      continue;
    }
    // A sliding joint whose end velocity would point along its friction impulse has been
    // over-braked: let it stick again.
    bool changed = false;
    for (int i = 0; i < n && !changed; ++i) {
      if (stuck[i] || !(limit[i] > T(0.0))) continue;
      const T v = v_free[i] + a.row(i).dot(impulse);
      if (v * impulse[i] > T(1e-15) * abs(impulse[i])) {
        stuck[i] = true;
        changed = true;
      }
    }
    if (!changed) return;
  }
}

}  // namespace smc::plant
