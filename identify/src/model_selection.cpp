#include "smc/identify/model_selection.h"

#include <algorithm>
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
            ServoModelKind::kLoadDependent,  ServoModelKind::kLoadStiction,
            ServoModelKind::kLoadAsymmetric, ServoModelKind::kTransferFunction};
  }
  std::vector<ServoModelKind> out;
  size_t start = 0;
  while (start <= name.size()) {
    const size_t comma = name.find(',', start);
    const std::string one =
        name.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const ServoModelKind k = parse_model(one);
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace smc::identify
