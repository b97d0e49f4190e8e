// The servo models of the identification and their parameters: one ParameterSpec table per
// model (name, unit, starting value, bounds, and the reported parameter it becomes), from
// which the fit's starting point, its bounds and the reported estimates are derived.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace smc::identify {

enum class ServoModelKind {
  kCoulombViscous,
  kStribeck,
  kLoadDependent,
  kTransferFunction,
  kLoadStiction,   // load-dependent, the load term with a static excess (Stribeck shape)
  kLoadAsymmetric  // load-dependent, another ratio when the load back-drives the motor
};
const char* model_name(ServoModelKind kind);
// Parses "coulomb-viscous", "stribeck", "load-dependent", "transfer-function",
// "load-stiction", "load-asymmetric"; throws std::invalid_argument.
ServoModelKind parse_model(const std::string& name);

// One parameter in the parametrisation the fit works in (the order of the fit's parameter
// vector, fitted_parameters, and of `ServoFitResult::covariance`).
struct ParameterSpec {
  std::string_view name;  // fitted coordinate, e.g. "torque_per_volt_nm_per_v"
  std::string_view unit;  // its unit, e.g. "N·m/V"
  double initial = 0.0;   // starting value of the fit [unit]
  double lower = 0.0;     // lower bound [unit]
  double upper = 0.0;     // upper bound [unit]
  // The estimate it is reported as (ServoFitResult::parameters, the identification file):
  // the same quantity except α = k_t/R → k_t, β = k_t²/R → R and τ_s − τ_c → τ_s.
  std::string_view reported_name;
  std::string_view reported_unit;
};

// The table of a model: the three physical models share one (SPEC eq. 3; the simpler
// variants hold some parameters fixed), the transfer function has its own (SPEC eq. 5).
std::span<const ParameterSpec> parameter_specs(ServoModelKind kind);

// The starting point of the fit in the fitted parametrisation (the tables' `initial`).
std::vector<double> initial_parameters(ServoModelKind kind);

}  // namespace smc::identify
