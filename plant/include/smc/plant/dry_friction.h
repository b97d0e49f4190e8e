// The coupled dry friction of an arm over one time step (SPEC §2 static band), templated on
// the scalar: the plant solves it in double; the whole-arm identification's rollout takes the
// end velocities from dry_friction_velocity, in ceres::Jet (the active set chosen on the
// values, in double; the velocities of that set solved once in Jets, which carry the
// derivatives).
#pragma once

#include <Eigen/Cholesky>
#include <array>
#include <cmath>
#include <type_traits>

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

namespace detail {

template <typename T>
double value_of(const T& x) {
  if constexpr (std::is_floating_point_v<T>) {
    return x;
  } else {
    return x.a;  // ceres::Jet
  }
}

}  // namespace detail

// The velocities an arm ends a step with under coupled dry friction, from its mass matrix M
// and the momentum it would end the step with without friction, M v_free = M v + dt (τ − h):
// the active set (which joints stick) from solve_dry_friction on the values, in double; then,
// with p_C = ∓limit_C on the sliding joints C and v_S = 0 on the sticking ones S,
//   M_CC v_C = (M v_free)_C + p_C,
// one Cholesky solve of the sliding joints' block in T (the sticking joints' impulses, which
// M v = M v_free + p also gives, are not needed). With T a Jet the derivatives are those of
// the solution for that active set, exact away from a change of the set.
template <typename T>
void dry_friction_velocity(const JointMatrix<T>& m, const JointVector<T>& momentum,
                           const JointVector<T>& limit, JointVector<T>& v,
                           Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, kMaxJoints, 1>& stuck) {
  const int n = static_cast<int>(momentum.size());
  JointMatrixd md(n, n);
  JointVectord bd(n), ld(n), pd(n);
  for (int r = 0; r < n; ++r) {
    bd[r] = detail::value_of(momentum[r]);
    ld[r] = detail::value_of(limit[r]);
    for (int c = 0; c < n; ++c) md(r, c) = detail::value_of(m(r, c));
  }
  const Eigen::LLT<JointMatrixd> llt(md);
  const JointMatrixd a = llt.solve(JointMatrixd::Identity(n, n));
  const JointVectord v_free = llt.solve(bd);
  solve_dry_friction<double>(a, v_free, ld, pd, stuck);
  std::array<int, kMaxJoints> sliding{};
  int n_c = 0;
  for (int i = 0; i < n; ++i) {
    if (!stuck[i]) sliding[static_cast<size_t>(n_c++)] = i;
  }
  v.setZero(n);
  if (n_c == 0) return;
  JointMatrix<T> m_cc(n_c, n_c);
  JointVector<T> rhs(n_c);
  for (int r = 0; r < n_c; ++r) {
    const int i = sliding[static_cast<size_t>(r)];
    rhs[r] = momentum[i];
    if (pd[i] > 0.0) rhs[r] += limit[i];
    if (pd[i] < 0.0) rhs[r] -= limit[i];
    for (int c = 0; c < n_c; ++c) m_cc(r, c) = m(i, sliding[static_cast<size_t>(c)]);
  }
  const JointVector<T> v_c = m_cc.llt().solve(rhs);
  for (int r = 0; r < n_c; ++r) v[sliding[static_cast<size_t>(r)]] = v_c[r];
}

}  // namespace smc::plant
