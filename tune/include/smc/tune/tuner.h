// Gain optimisation with NLopt (SPEC §6): a global stage then a local stage over the unit box
// of a Parametrization, starting from the documented default gains. Deterministic for a given
// seed. The batch-evaluating search (global `latin-hypercube`, then `local_starts` local
// searches in lock-step rounds) hands the evaluator many candidates at once, which a
// distributed run (smc/tune/distributed.h) spreads over ranks; its result does not depend on
// how many ranks or threads evaluate them. Every evaluation is appended to a checkpoint (JSON
// lines); a run restarted on the same checkpoint replays the optimiser and takes finished
// evaluations from it instead of running them again, so a killed batch resumes where it stopped and
// ends with the same result.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "smc/tune/evaluator.h"
#include "smc/tune/parametrization.h"

namespace smc::tune {

// The batch-evaluating global stage: a Latin-hypercube design of the global budget's points
// over the unit box, seeded by TuneOptions::seed (splitmix64: the same points on every
// platform), evaluated kDesignRound candidates per round.
inline constexpr const char* kLatinHypercube = "latin-hypercube";
inline constexpr int kDesignRound = 32;

struct TuneOptions {
  // NLopt name (GN_CRS2_LM, GN_DIRECT_L, GN_ISRES, ...), kLatinHypercube, or "" (none)
  std::string global_algorithm = "GN_CRS2_LM";
  int global_evaluations = 60;
  std::string local_algorithm = "LN_BOBYQA";  // NLopt name (LN_SBPLX, LN_COBYLA, ...) or ""
  int local_evaluations = 60;
  // Budgets that fit the search's dimension d: when > 0 they replace the absolute ones
  // (evaluations = per-dimension figure × d), so that every controller gets the same budget
  // per tuned gain (docs/tune.md, "Fair budgets").
  int global_evaluations_per_dimension = 0;
  int local_evaluations_per_dimension = 0;
  // The global stage's population (CRS2, ISRES, MLSL), set explicitly; 0: the rule
  // population_rule(d) (NLopt's own default, 10 (d + 1), would spend a 50-evaluation budget on
  // the initial random population of a 10-gain search).
  int population = 0;
  // Local searches run at once from the best distinct points found so far (ties: the earlier
  // evaluation), the local budget split between them; each round evaluates one point of every
  // search still running, in the searches' order. 1: one search from the best point.
  int local_starts = 1;
  // The budgets and population for a search of `dimension` gains.
  int global_budget(int dimension) const;
  int local_budget(int dimension) const;
  int population_for(int dimension) const;
  double max_wall_time_s = 1800.0;  // per stage
  std::uint64_t seed = 1;
  std::string checkpoint_path;  // empty: no checkpoint

  void validate() const;  // throws std::invalid_argument naming the field
};

struct TuneProgress {
  int evaluation = 0;  // 1-based, over both stages
  int budget = 0;      // planned evaluations
  double cost = 0.0, best_cost = 0.0;
  bool from_checkpoint = false;
};

struct TuneSummary {
  std::vector<double> best_point;
  control::GainSet best_gains;
  double best_cost = 0.0;
  double default_cost = 0.0;
  int evaluations = 0;      // all, including those taken from the checkpoint
  int from_checkpoint = 0;  // taken from the checkpoint
  double wall_time_s = 0.0;
  std::string termination;                // NLopt's result of each stage
  std::vector<double> best_cost_history;  // best cost after each evaluation

  std::string brief() const;
};

// The global stage's population for d tuned gains when the batch does not set one: 2 (d + 1),
// more than the d + 1 CRS2 needs — enough points to span the box, few enough that most of the
// budget goes to the evolution.
int population_rule(int dimension);

// Evaluates candidates (points of the unit box) at once: one Evaluation per point, in their
// order, each a function of its point only. The tuner hands it every round of candidates.
using BatchObjective =
    std::function<std::vector<Evaluation>(const std::vector<std::vector<double>>& points)>;

TuneSummary tune(const Parametrization& space, const BatchObjective& evaluate,
                 const TuneOptions& options,
                 const std::function<void(const TuneProgress&)>& progress = {});

// The same, evaluating each candidate with `evaluator` in this process.
TuneSummary tune(const Parametrization& space, const Evaluator& evaluator,
                 const TuneOptions& options,
                 const std::function<void(const TuneProgress&)>& progress = {},
                 const ScenarioProgress& scenarios = {});

}  // namespace smc::tune
