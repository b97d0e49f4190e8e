// What `smc tune --json` writes: per job the training and held-out costs of the default and
// the tuned gains, the tuned gains and where they were exported, and the batch's wall time.
// to_json / from_json give exactly the JSON keys of that file (docs/tune.md); the report
// reads it back through from_json.
#pragma once

#include <cmath>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "smc/control/controller.h"

namespace smc::tune {

// One job of a batch, after its tuning and the held-out scoring of its gains.
struct JobSummary {
  std::string name;                   // the job's name (stem of its output files)
  std::string controller;             // controller tuned (SPEC §4 name: abnftsmc, tdc, ...)
  double default_cost = NAN;          // J (SPEC §6) of the default gains, training
  double tuned_cost = NAN;            // J of the tuned gains, training scenarios
  double holdout_default_cost = NAN;  // J of the default gains, held-out scenarios
  double holdout_tuned_cost = NAN;    // J of the tuned gains, held-out scenarios
  double holdout_default_rms_error_rad = NAN;    // [rad] RMS tracking error, default gains
  double holdout_tuned_rms_error_rad = NAN;      // [rad] RMS tracking error, tuned gains
  double holdout_kinematic_rms_error_rad = NAN;  // [rad] kinematic control, same scenarios
  // The out-of-distribution held-out set (OodSpec; NaN when the job has none).
  double ood_default_cost = NAN, ood_tuned_cost = NAN;
  double ood_default_rms_error_rad = NAN, ood_tuned_rms_error_rad = NAN;  // [rad]
  double ood_kinematic_rms_error_rad = NAN;                               // [rad]
  int evaluations = 0;                  // all, including those from the checkpoint
  int evaluations_from_checkpoint = 0;  // taken from the checkpoint, not run again
  double wall_time_s = 0.0;             // [s] the tuner's wall time for the job
  std::string termination;              // NLopt's result of each stage
  std::string gains_file;               // path of the exported gain file
  control::GainSet gains;               // tuned gains (name -> one or n_joints values)
};

// The whole batch, in the order its jobs ran.
struct BatchSummary {
  std::vector<JobSummary> jobs;
  double wall_time_s = 0.0;  // [s] the batch's wall time, preparation and exports included
  // How it ran (smc/tune/distributed.h): processes, threads in each, and rank 0's
  // communication: seconds inside MPI calls (waiting for slower ranks included), rounds, and
  // the time of one round's messages alone (measured after the batch; 0 with one process).
  int ranks = 1;
  int threads_per_rank = 1;
  double communication_s = 0.0;        // [s]
  long long communication_rounds = 0;  // rounds of candidates sent to the ranks
  double round_messages_s = 0.0;       // [s]
  double rounds_s = 0.0;               // [s] rank 0's wall time in the rounds (compute included)
  // The rounds by their (candidate, scenario) tasks: {tasks, rounds}, fewest tasks first.
  std::vector<std::pair<long long, long long>> round_tasks{};
};

// JSON of `smc tune --json`. A non-finite number is written as null and read back as NaN.
// A batch of one job also carries that job's costs and evaluations at the top level (read
// back from the job). from_json throws nlohmann::json::exception naming a missing or
// mistyped key.
void to_json(nlohmann::json& j, const JobSummary& s);
void from_json(const nlohmann::json& j, JobSummary& s);
void to_json(nlohmann::json& j, const BatchSummary& s);
void from_json(const nlohmann::json& j, BatchSummary& s);

}  // namespace smc::tune
