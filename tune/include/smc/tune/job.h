// One job of a tuning batch, end to end: the fingerprint of what determines its evaluations,
// its robot, scenarios, search space and evaluators (prepare_job), then the tuner, the
// held-out scoring and the gain file with its provenance (run_job). `smc tune` is this, job
// after job, with the console output and the convergence plot around it.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "smc/plant/robot_description.h"
#include "smc/tune/batch.h"
#include "smc/tune/batch_summary.h"
#include "smc/tune/evaluator.h"
#include "smc/tune/parametrization.h"
#include "smc/tune/scenario.h"
#include "smc/tune/tuner.h"

namespace smc::tune {

// The revision of what an evaluation computes (the plant, the control loop, the controllers'
// laws), part of every fingerprint: bumped when a change of the code makes old costs wrong, so
// that a batch resumed after an upgrade does not mix costs from two versions. 2: the aligned
// TDE estimate and ABNFTSMC's anti-windup; 3: the global population set explicitly (2 (d + 1)).
inline constexpr int kEvaluationRevision = 3;

// A fingerprint (10 hex digits) of everything that determines a job's evaluations: robot,
// controller, control period, assumed latency, identification, scenarios, weights, optimiser
// and kEvaluationRevision. The job's checkpoint (<job>.<fingerprint>.checkpoint.jsonl) is only
// valid for the same fingerprint.
// `inputs`: what else the evaluations depend on that the job's fields do not name (prepare_job
// passes the robot's and identifications' hashes and the assumed latency when the robot
// carries identifications); empty adds nothing.
std::string job_fingerprint(const TuneJob& job, const std::string& inputs = "");

// What a job runs on: its robot, scenarios, search space and evaluators, every one checked.
struct PreparedJob {
  plant::RobotDescription robot;            // the job's robot, as the controller knows it
  IdentificationProvenance identification;  // hashes of the identification (empty: none)
  // What the controller and converter are told of the latency [s]: the job's
  // assumed_latency_s if it states one, else the largest identified read delay of the robot's
  // joints, else the default.
  double assumed_latency_s = control::kAssumedBusLatencyS;
  std::optional<double> identified_read_delay_s;  // the robot's largest one [s], if identified
  std::string fingerprint;        // job_fingerprint with the robot's identifications (checkpoints)
  std::vector<Scenario> holdout;  // held-out scenarios (at least one)
  std::unique_ptr<Parametrization> space;    // the controller's search space
  std::unique_ptr<Evaluator> train_eval;     // the job's controller on the training scenarios
  std::unique_ptr<Evaluator> holdout_eval;   // the job's controller on the held-out scenarios
  std::unique_ptr<Evaluator> kinematic;      // kinematic control on the held-out scenarios
  std::vector<Scenario> ood;                 // out-of-distribution scenarios (may be empty)
  std::unique_ptr<Evaluator> ood_eval;       // the job's controller on them (null: none)
  std::unique_ptr<Evaluator> ood_kinematic;  // kinematic control on them (null: none)
};

// Builds job `index` (0-based) of the batch file `batch_path` (for messages), its evaluators
// running `threads` scenarios in parallel. Throws InputError naming the batch, the job's line
// and field (or the identification file's).
PreparedJob prepare_job(const TuneJob& job, std::size_t index, const std::string& batch_path,
                        int threads);

class JobRanks;

struct JobRunOptions {
  std::string out_dir;       // <job>.gains.yaml and the checkpoint go here (created)
  std::string tool = "smc";  // provenance.tool of the gain file, e.g. "smc 0.1.0"
  std::function<void(const TuneProgress&)> progress;  // after each evaluation; may be empty
  // Within each evaluation (the tuner's, and the held-out and out-of-distribution scoring
  // after it: `what` says which), after each scenario: done and total. May be empty.
  std::function<void(const char* what, std::size_t done, std::size_t total)> scenarios{};
  // Every evaluation (tuning and scoring) over these ranks (smc/tune/distributed.h); null:
  // in this process.
  JobRanks* ranks = nullptr;
};

struct JobResult {
  JobSummary summary;  // what `smc tune --json` writes for the job
  TuneSummary tuning;  // the tuner's own summary (brief(), the best cost per evaluation)
  std::size_t holdout_scenarios = 0;  // number of held-out scenarios scored
};

// Tunes the job from its default gains (resuming from its checkpoint in out_dir), scores the
// default and tuned gains and kinematic control on the held-out scenarios, and exports the
// tuned gains to out_dir/<job>.gains.yaml (dynamic converter, provenance: robot, job, batch
// fingerprint, costs, evaluations, tool, date and the identification's hashes).
JobResult run_job(const TuneJob& job, const PreparedJob& prepared, const JobRunOptions& options);

}  // namespace smc::tune
