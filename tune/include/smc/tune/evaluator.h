// The cost of a candidate gain set (SPEC §6): closed-loop simulation on the Bullet arm over a
// batch of scenarios,
//   J(θ) = mean over scenarios of [w_rms RMS(e) + w_max max|e| + w_tv TV(q_cmd) + w_u mean|τ|
//                                  + w_sat (PWM-saturated fraction)] + divergence penalty.
// Scenarios run in parallel threads; their costs are summed in scenario order, so the result
// does not depend on the thread count.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "smc/control/closed_loop.h"
#include "smc/control/controller.h"
#include "smc/control/converter.h"
#include "smc/tune/scenario.h"

namespace smc::tune {

struct CostWeights {
  double rms = 1.0;          // per rad of RMS tracking error
  double max = 0.2;          // per rad of maximum error
  double tv = 0.002;         // per rad/s of goal total variation (chattering)
  double torque = 0.0;       // per N·m of mean |τ_m|
  double saturation = 0.05;  // per unit of PWM-saturated fraction
  double divergence = 10.0;  // added for a run that diverged (and stopped early)

  void validate() const;
};

struct Evaluation {
  double cost = 0.0;
  double rms_error_rad = 0.0;  // mean over scenarios
  double max_error_rad = 0.0;  // mean over scenarios
  double tv_cmd_rad_per_s = 0.0;
  double saturation_fraction = 0.0;
  int diverged = 0;  // scenarios that diverged
};

// Called after each scenario of one evaluation, from whichever thread ran it (one call at a
// time): scenarios done and their number. For the progress of long evaluations.
using ScenarioProgress = std::function<void(std::size_t done, std::size_t total)>;

class Evaluator {
 public:
  // `nominal` is what the controller knows; each scenario perturbs it for the plant. The
  // converter is told `assumed_latency_s` (its lookahead: lookahead_rule_s), never a
  // scenario's true latency.
  Evaluator(plant::RobotDescription nominal, std::string controller,
            const std::vector<Scenario>& scenarios, CostWeights weights,
            double control_period_s = 0.002, int threads = 1,
            double assumed_latency_s = control::kAssumedBusLatencyS);

  Evaluation evaluate(const control::GainSet& gains, const ScenarioProgress& progress = {}) const;

  std::size_t scenario_count() const { return cases_.size(); }
  // Runs (candidate, scenario) tasks on the evaluator's threads: task t is scenario
  // t % scenario_count() of candidates[t / scenario_count()]. Returns one result per task, in
  // the order of `tasks`. A task's result depends on its gains and scenario only, whichever
  // thread or process runs it (a distributed run splits the tasks over ranks this way).
  std::vector<Evaluation> evaluate_tasks(const std::vector<control::GainSet>& candidates,
                                         const std::vector<std::size_t>& tasks,
                                         const ScenarioProgress& progress = {}) const;
  // One candidate's cost from its scenario_count() per-scenario results (in scenario order):
  // the mean, summed in scenario order. Every evaluation is reduced by this.
  Evaluation reduce(const Evaluation* per_scenario) const;

 private:
  struct Case {
    std::unique_ptr<plant::PlantModel> model;
    std::unique_ptr<plant::Trajectory> trajectory;
  };
  Evaluation run_case(const Case& c, const control::GainSet& gains) const;

  plant::RobotDescription nominal_;
  std::string controller_;
  std::vector<Case> cases_;
  CostWeights weights_;
  double period_s_;
  int threads_;
  control::ConverterParams converter_;
};

}  // namespace smc::tune
