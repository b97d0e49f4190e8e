// Internal: the whole-arm fit's residual block for one log (whole_arm.cpp): the arm's free
// rollout (arm_rollout.h) minus the measured positions, every joint's, with its Jacobian by
// forward-mode automatic differentiation in Jets that carry only what is free: each servo's
// six fitted parameters, the payload's four, the read delay, the log's N initial positions and
// the reading noise and the N encoders' position offsets (8 N + 6 derivatives; 30 for three
// joints; the noise's and the offsets' columns are computed whether or not the fit frees them). The
// Stribeck velocities, which the fit always holds (WholeArmProblem's SubsetManifold), are
// constants: their Jacobian columns are zero. The dynamics are differentiated through
// LiftedArmDynamics.
#pragma once

#include <ceres/ceres.h>

#include <array>
#include <vector>

#include "arm_rollout.h"

namespace smc::identify::detail {

// The parameter blocks, in this order: every servo's kArmServoParams (N of them, joint-major),
// the payload's kArmPayloadParams, the read delay [s], the log's initial positions [rad] (N),
// the reading noise [rad] (rollout_arm's reading_noise_rad: ≤ 0, the readings continuous), the
// encoders' position offsets [rad] (N; rollout_arm's position_offset_rad).
template <int N>
class ArmCost final : public ceres::CostFunction {
 public:
  static constexpr int kServoBlock = kArmServoParams * N;
  static constexpr int kDerivatives = (kArmServoParams - 1) * N + kArmPayloadParams + 1 + N + 1 + N;
  using Jet = ceres::Jet<double, kDerivatives>;

  ArmCost(const ArmRolloutSetup& setup, const ArmFitLog& log) : setup_(setup), log_(log) {
    set_num_residuals(N * log.samples);
    *mutable_parameter_block_sizes() = {kServoBlock, kArmPayloadParams, 1, N, 1, N};
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const size_t m = static_cast<size_t>(N * log_.samples);
    if (jacobians == nullptr) {
      std::vector<const double*> blocks(N);
      for (int j = 0; j < N; ++j)
        blocks[static_cast<size_t>(j)] = parameters[0] + kArmServoParams * j;
      std::vector<double> q(m);
      rollout_arm<double>(setup_, log_, blocks, parameters[1], parameters[2][0], parameters[3],
                          q.data(), parameters[4], parameters[5]);
      for (size_t i = 0; i < m; ++i) residuals[i] = q[i] - log_.position_rad[i];
      return true;
    }
    // Seed one derivative per free parameter; servo_column[c]: the derivative of the servo
    // block's entry c (-1: held).
    std::array<Jet, kServoBlock> servo;
    std::array<int, kServoBlock> servo_column{};
    int d = 0;
    for (int c = 0; c < kServoBlock; ++c) {
      const bool held = c % kArmServoParams == kArmStribeckV;
      servo_column[static_cast<size_t>(c)] = held ? -1 : d;
      servo[static_cast<size_t>(c)] = held ? Jet(parameters[0][c]) : Jet(parameters[0][c], d++);
    }
    std::array<Jet, kArmPayloadParams> payload;
    for (int k = 0; k < kArmPayloadParams; ++k)
      payload[static_cast<size_t>(k)] = Jet(parameters[1][k], d++);
    const int delay_column = d;
    const Jet delay(parameters[2][0], d++);
    const int q0_column = d;
    std::array<Jet, N> q0;
    for (int j = 0; j < N; ++j) q0[static_cast<size_t>(j)] = Jet(parameters[3][j], d++);
    const int noise_column = d;
    const Jet noise(parameters[4][0], d++);
    const int offset_column = d;
    std::array<Jet, N> offset;
    for (int j = 0; j < N; ++j) offset[static_cast<size_t>(j)] = Jet(parameters[5][j], d++);
    std::vector<const Jet*> blocks(N);
    for (int j = 0; j < N; ++j) blocks[static_cast<size_t>(j)] = servo.data() + kArmServoParams * j;
    std::vector<Jet> q(m);
    rollout_arm<Jet, N>(setup_, log_, blocks, payload.data(), delay, q0.data(), q.data(), &noise,
                        offset.data());
    for (size_t i = 0; i < m; ++i) {
      residuals[i] = q[i].a - log_.position_rad[i];
      const Jet& r = q[i];
      if (jacobians[0] != nullptr) {
        double* row = jacobians[0] + i * kServoBlock;
        for (int c = 0; c < kServoBlock; ++c) {
          const int col = servo_column[static_cast<size_t>(c)];
          row[c] = col < 0 ? 0.0 : r.v[col];
        }
      }
      if (jacobians[1] != nullptr) {
        for (int k = 0; k < kArmPayloadParams; ++k) {
          jacobians[1][i * kArmPayloadParams + static_cast<size_t>(k)] =
              r.v[delay_column - kArmPayloadParams + k];
        }
      }
      if (jacobians[2] != nullptr) jacobians[2][i] = r.v[delay_column];
      if (jacobians[3] != nullptr) {
        for (int j = 0; j < N; ++j)
          jacobians[3][i * N + static_cast<size_t>(j)] = r.v[q0_column + j];
      }
      if (jacobians[4] != nullptr) jacobians[4][i] = r.v[noise_column];
      if (jacobians[5] != nullptr) {
        for (int j = 0; j < N; ++j)
          jacobians[5][i * N + static_cast<size_t>(j)] = r.v[offset_column + j];
      }
    }
    return true;
  }

 private:
  const ArmRolloutSetup& setup_;
  const ArmFitLog& log_;
};

// The largest arm the fit is compiled for.
constexpr int kMaxWholeArmJoints = 6;

// ArmCost<n> for 1 <= n <= kMaxWholeArmJoints (arm_cost_*.cpp instantiate them in two
// translation units, which a parallel build compiles side by side); nullptr otherwise.
ceres::CostFunction* make_arm_cost(int n, const ArmRolloutSetup& setup, const ArmFitLog& log);
ceres::CostFunction* make_arm_cost_small(int n, const ArmRolloutSetup& setup, const ArmFitLog& log);
ceres::CostFunction* make_arm_cost_large(int n, const ArmRolloutSetup& setup, const ArmFitLog& log);

}  // namespace smc::identify::detail
