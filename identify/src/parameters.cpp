#include "smc/identify/parameters.h"

#include <stdexcept>

#include "parameter_table.h"

namespace smc::identify {

const char* model_name(ServoModelKind kind) {
  switch (kind) {
    case ServoModelKind::kCoulombViscous:
      return "coulomb-viscous";
    case ServoModelKind::kStribeck:
      return "stribeck";
    case ServoModelKind::kLoadDependent:
      return "load-dependent";
    case ServoModelKind::kTransferFunction:
      return "transfer-function";
    case ServoModelKind::kLoadStiction:
      return "load-stiction";
    case ServoModelKind::kLoadAsymmetric:
      return "load-asymmetric";
  }
  return "?";
}

ServoModelKind parse_model(const std::string& name) {
  for (const auto k : {ServoModelKind::kCoulombViscous, ServoModelKind::kStribeck,
                       ServoModelKind::kLoadDependent, ServoModelKind::kTransferFunction,
                       ServoModelKind::kLoadStiction, ServoModelKind::kLoadAsymmetric}) {
    if (name == model_name(k)) return k;
  }
  throw std::invalid_argument("unknown model '" + name +
                              "' (one of: coulomb-viscous, stribeck, load-dependent, "
                              "transfer-function, load-stiction, load-asymmetric)");
}

std::span<const ParameterSpec> parameter_specs(ServoModelKind kind) {
  if (kind == ServoModelKind::kTransferFunction) return detail::kTfSpecs;
  return detail::kPhysicalSpecs;
}

std::vector<double> initial_parameters(ServoModelKind kind) {
  // One allocation of the exact size: Ceres orders the covariance's parameter blocks by
  // address, so the heap layout of the fit (and the last digits of σ) follows from it.
  const std::span<const ParameterSpec> specs = parameter_specs(kind);
  std::vector<double> p(specs.size());
  for (size_t i = 0; i < specs.size(); ++i) p[i] = specs[i].initial;
  return p;
}

}  // namespace smc::identify
