// Internal: the fit's residuals with their Jacobian, one call (for the derivative checks in
// tests/identify/servo_fit_test.cpp, which add identify/src to their include path).
#pragma once

#include <vector>

#include "smc/identify/servo_fit.h"

namespace smc::identify::detail {

// Residuals (simulated − measured position, per sample) of the model with fitted-space
// parameters `p` (physical: α = k_t/R, β = k_t²/R, J_a, τ_c, τ_s − τ_c, v_s, b, offset, μ,
// read delay; transfer function: ω_n, ζ, K, T_d, bias: the rows of parameter_specs), and, when
// `jacobian` is given, their derivatives by automatic differentiation (row-major, residuals ×
// parameters). Throws std::invalid_argument for a wrong parameter count.
void evaluate_residuals(ServoModelKind kind, const std::vector<double>& p, const FitLog& log,
                        const ServoFitOptions& options, std::vector<double>& residuals,
                        std::vector<double>* jacobian);

}  // namespace smc::identify::detail
