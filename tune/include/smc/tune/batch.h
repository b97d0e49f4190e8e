// Tuning batches: a YAML file listing jobs (robot, controller, scenarios, weights, optimiser),
// schema smc-batch/1. docs/tune.md shows a complete file.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "smc/control/converter.h"
#include "smc/tune/evaluator.h"
#include "smc/tune/scenario.h"
#include "smc/tune/tuner.h"

namespace smc::tune {

// The most scenarios of one kind (training + held-out, or out-of-distribution) a job may
// draw: each is drawn and held before the first evaluation.
inline constexpr int kMaxScenarios = 10'000;

struct TuneJob {
  std::string name;        // output file stem
  std::string robot;       // preset or robot YAML (relative paths: to the batch file)
  std::string controller;  // a controller with gains (not kinematic)
  double control_period_s = 0.002;
  // The bus latency the controller and converter are told (what the user measured or the
  // identification says): the converter's lookahead and the TDE's loop delay follow from it;
  // the scenarios' true latencies stay hidden from them.
  double assumed_latency_s = control::kAssumedBusLatencyS;
  // The batch states assumed_latency_s. Without it, a robot whose joints carry identifications
  // is assumed to have the largest identified read delay (prepare_job).
  bool assumed_latency_given = false;
  std::string identification;  // optional identification YAML: α and β uncertainties
  int train_scenarios = 16, holdout_scenarios = 16;
  std::uint64_t scenario_seed = 1;
  ScenarioSpec scenarios;
  OodSpec ood;  // the out-of-distribution held-out set (batch key `ood`)
  CostWeights weights;
  TuneOptions optimizer;
  std::map<std::string, int> lines;  // line of each field of the job in the batch ("robot", ...)
  int line = 0;                      // line of the job itself
};

// Parses and validates a batch; throws smc::InputError naming file, line and field.
std::vector<TuneJob> load_batch(const std::string& path);

// The jobs a run takes from a batch (`smc tune --robot --job`, smc.tune): every job's robot
// replaced by `robot` when it is not empty, and only the job named `job` when that is not
// empty (smc::InputError naming `job_option` and listing the jobs of `batch_path` when none has
// that name).
std::vector<TuneJob> select_jobs(std::vector<TuneJob> jobs, const std::string& robot,
                                 const std::string& job, const std::string& batch_path,
                                 const std::string& job_option);

// Where an identification came from, for the provenance of the gains tuned with it.
struct IdentificationProvenance {
  std::string identification_hash;  // FNV-1a 64 of the identification file's bytes
  std::string logs_hash;            // the file's provenance.logs_hash (empty if absent)
};

// Reads an identification YAML (smc-identification/1, identify::read_identification_file) and
// gives every one of the `n_joints` joints its joint model of α = k_t/R and β = k_t²/R
// (spec.identified_spread: the relative deviations of `derived`, capped at 0.29, and their
// correlation); the independent k_t and R deviations are set from the parameters as before
// (capped at 0.29), for the record. Throws smc::InputError naming file, line and field.
// Returns the provenance.
IdentificationProvenance apply_identification(const std::string& path, ScenarioSpec& spec,
                                              int n_joints);

// Gives each joint of `robot` whose servo model came from an identification (robot file
// `identification:`) and that has no spread yet the joint model of that identification
// (re-read with identify's reader; refused when it no longer hashes as it did when the robot
// was loaded). Returns whether any joint carries an identification.
bool apply_robot_identifications(const plant::RobotDescription& robot, ScenarioSpec& spec);

}  // namespace smc::tune
