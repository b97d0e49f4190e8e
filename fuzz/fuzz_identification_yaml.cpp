// Fuzz target: identification results, schema smc-identification/1
// (smc::identify::read_identification_file, what `identification:` in a batch names), and
// what tuning takes from them (smc::tune::apply_identification). Both read from a path only,
// so the input goes through a per-process temporary file.
#include <cmath>
#include <cstdint>
#include <exception>

#include "fuzz_util.h"
#include "smc/identify/identification_file.h"
#include "smc/tune/batch.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  static smc::fuzz::TempFile file("identification_yaml", ".yaml");
  const std::string& path = file.write(data, size);
  smc::identify::IdentificationFile parsed;
  try {
    parsed = smc::identify::read_identification_file(path);
  } catch (const std::exception& e) {
    return smc::fuzz::refused(e);
  }
  // What was accepted writes back and reads back the same.
  const std::string text = smc::identify::format_identification_file(parsed);
  SMC_FUZZ_CHECK(smc::identify::parse_identification_file(text, path) == parsed);
  smc::tune::ScenarioSpec spec;
  try {
    smc::tune::apply_identification(path, spec, 3);
  } catch (const std::exception& e) {
    return smc::fuzz::refused(e);
  }
  // Relative standard deviations, capped at 0.29 (docs/formats.md).
  for (const double s : {spec.torque_constant_rel_std, spec.resistance_rel_std}) {
    SMC_FUZZ_CHECK(s >= 0.0 && s <= 0.29);
  }
  // Every joint gets the identified α–β model, deviations capped at 0.29, |ρ| ≤ 1.
  SMC_FUZZ_CHECK(spec.identified_spread.size() == 3);
  for (const auto& j : spec.identified_spread) {
    SMC_FUZZ_CHECK(j.has_value());
    SMC_FUZZ_CHECK(j->torque_per_volt_rel_std >= 0.0 && j->torque_per_volt_rel_std <= 0.29);
    SMC_FUZZ_CHECK(j->back_emf_damping_rel_std >= 0.0 && j->back_emf_damping_rel_std <= 0.29);
    SMC_FUZZ_CHECK(std::abs(j->correlation) <= 1.0);
  }
  return 0;
}
