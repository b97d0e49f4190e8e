// Tuning batches: a YAML file listing jobs (robot, controller, scenarios, weights, optimiser),
// schema smc-batch/1. docs/tune.md shows a complete file.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "smc/tune/evaluator.h"
#include "smc/tune/scenario.h"
#include "smc/tune/tuner.h"

namespace smc::tune {

struct TuneJob {
  std::string name;        // output file stem
  std::string robot;       // preset or robot YAML (relative paths: to the batch file)
  std::string controller;  // a controller with gains (not kinematic)
  double control_period_s = 0.002;
  std::string identification;  // optional identification YAML: k_t and R uncertainties
  int train_scenarios = 16, holdout_scenarios = 16;
  std::uint64_t scenario_seed = 1;
  ScenarioSpec scenarios;
  CostWeights weights;
  TuneOptions optimizer;
  std::map<std::string, int> lines;  // line of each field of the job in the batch ("robot", ...)
  int line = 0;                      // line of the job itself
};

// Parses and validates a batch; throws smc::InputError naming file, line and field.
std::vector<TuneJob> load_batch(const std::string& path);

// Where a job's servo spread came from, for the gain file's provenance.
struct IdentificationProvenance {
  std::string identification_hash;  // content hash of the identification file
  std::string logs_hash;            // hash of the logs it was fitted on
};

// Reads an identification YAML (smc-identification/1) and sets the scenario spec's relative
// standard deviations of k_t and R from it (independent normals: the correlation between
// them is not used). Returns the provenance: the file's content hash and the hash of the logs
// it was fitted on.
IdentificationProvenance apply_identification(const std::string& path, ScenarioSpec& spec);

}  // namespace smc::tune
