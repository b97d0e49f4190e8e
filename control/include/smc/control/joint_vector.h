// Joint vectors of the controllers' real-time path: fixed size N or bounded dynamic size.
#pragma once

#include <Eigen/Core>

#include "smc/plant/types.h"

namespace smc::control {

// Joint vector of fixed size N (1..7) or, for N = Eigen::Dynamic, of dynamic size with a fixed
// maximum (stack storage): neither allocates. Vec<Eigen::Dynamic> is plant::JointVectord.
template <int N>
using Vec = Eigen::Matrix<double, N, 1, 0, (N == Eigen::Dynamic ? plant::kMaxJoints : N), 1>;

// A zero vector of fixed size N, or an empty one for Eigen::Dynamic: the default of the fields
// that a caller may leave unset (a fixed-size Eigen vector is otherwise uninitialised).
template <int N>
Vec<N> zero_or_empty() {
  if constexpr (N == Eigen::Dynamic) {
    return Vec<N>();
  } else {
    return Vec<N>::Zero();
  }
}

}  // namespace smc::control
