#include "smc/identify/model_selection.h"

#include <stdexcept>

namespace smc::identify {

size_t select_model(const std::vector<double>& scores) {
  if (scores.empty()) throw std::invalid_argument("select_model: no candidate");
  size_t best = 0;
  double best_key = 1e300;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (scores[i] < best_key) {
      best = i;
      best_key = scores[i];
    }
  }
  return best;
}

std::vector<ServoModelKind> candidate_models(const std::string& name) {
  if (name == "all") {
    return {ServoModelKind::kCoulombViscous, ServoModelKind::kStribeck,
            ServoModelKind::kLoadDependent, ServoModelKind::kTransferFunction};
  }
  return {parse_model(name)};
}

}  // namespace smc::identify
