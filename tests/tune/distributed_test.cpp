// The batch-evaluating search and the rounds of a distributed run: the result is the same
// however a round's candidates and scenarios are split (threads, ranks, order of evaluation),
// and rank 0's reduction of a round equals the in-process evaluation bit for bit.
#include "smc/tune/distributed.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "smc/tune/tuner.h"

namespace smc::tune {
namespace {

struct Small {
  plant::RobotDescription robot = plant::load_robot("cool3");
  std::vector<Scenario> scenarios = [] {
    ScenarioSpec spec;
    spec.duration_s = 0.8;
    return draw_scenarios(spec, 3, 3, 4);
  }();
  Parametrization space{"tdc", robot};
};

TuneOptions batch_search() {
  TuneOptions o;
  o.global_algorithm = kLatinHypercube;
  o.global_evaluations = 10;
  o.local_evaluations = 9;
  o.local_starts = 3;
  o.seed = 3;
  return o;
}

TEST(Tuner, TheBatchSearchIsTheSameHoweverItsRoundsAreEvaluated) {
  const Small s;
  const Evaluator one_thread(s.robot, "tdc", s.scenarios, CostWeights{}, 0.002, 1);
  const Evaluator three_threads(s.robot, "tdc", s.scenarios, CostWeights{}, 0.002, 3);
  const TuneSummary reference = tune(s.space, one_thread, batch_search());
  // Each round's candidates evaluated one by one, last first, on three threads.
  std::vector<std::size_t> round_sizes;
  const BatchObjective reversed = [&](const std::vector<std::vector<double>>& points) {
    round_sizes.push_back(points.size());
    std::vector<Evaluation> out(points.size());
    for (std::size_t i = points.size(); i-- > 0;)
      out[i] = three_threads.evaluate(s.space.gains(points[i]));
    return out;
  };
  const TuneSummary other = tune(s.space, reversed, batch_search());
  EXPECT_EQ(other.best_point, reference.best_point);
  EXPECT_EQ(other.best_cost, reference.best_cost);
  EXPECT_EQ(other.best_cost_history, reference.best_cost_history);
  EXPECT_EQ(reference.evaluations, 1 + 10 + 9);
  EXPECT_LT(reference.best_cost, reference.default_cost);
  // The design in one round, then rounds of one point from each of the three searches.
  ASSERT_GE(round_sizes.size(), 3u);
  EXPECT_EQ(round_sizes[1], 10u);
  EXPECT_EQ(round_sizes[2], 3u);
  EXPECT_NE(reference.termination.find("3 searches"), std::string::npos) << reference.termination;
}

TEST(Tuner, TheLatinHypercubeHasOnePointInEverySliceOfEveryCoordinate) {
  const Small s;
  std::vector<std::vector<double>> design;
  const BatchObjective record = [&](const std::vector<std::vector<double>>& points) {
    if (design.empty() && points.size() > 1) design = points;
    return std::vector<Evaluation>(points.size(), Evaluation{1.0});
  };
  TuneOptions o = batch_search();
  o.global_evaluations = 20;
  o.local_algorithm = "";
  tune(s.space, record, o);
  ASSERT_EQ(design.size(), 20u);
  for (int k = 0; k < s.space.dimension(); ++k) {
    std::set<int> slices;
    for (const auto& x : design)
      slices.insert(static_cast<int>(x[static_cast<std::size_t>(k)] * 20));
    EXPECT_EQ(slices.size(), 20u) << "coordinate " << k;
  }
}

TEST(Tuner, LocalStartsAreValidated) {
  TuneOptions o = batch_search();
  o.local_starts = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.local_starts = 300;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(Distributed, ARoundOnOneProcessEqualsTheEvaluatorBitForBit) {
  TuneJob job;
  job.name = "round";
  job.robot = "cool3";
  job.controller = "tdc";
  job.train_scenarios = 3;
  job.holdout_scenarios = 1;
  job.scenarios.duration_s = 0.6;
  job.ood.count = 0;
  const PreparedJob p = prepare_job(job, 0, "test.yaml", 2);
  SerialCommunicator comm;
  JobRanks ranks(comm, 0, p);
  std::vector<double> other(static_cast<std::size_t>(p.space->dimension()), 0.3);
  const auto round = ranks.evaluate(EvaluatorId::kTraining, {p.space->default_point(), other});
  ASSERT_EQ(round.size(), 2u);
  EXPECT_EQ(round[0].cost, p.train_eval->evaluate(p.space->gains(p.space->default_point())).cost);
  EXPECT_EQ(round[1].cost, p.train_eval->evaluate(p.space->gains(other)).cost);
  EXPECT_EQ(round[1].rms_error_rad, p.train_eval->evaluate(p.space->gains(other)).rms_error_rad);
  const auto kinematic = ranks.evaluate(EvaluatorId::kKinematic, {{}});
  EXPECT_EQ(kinematic[0].cost, p.kinematic->evaluate({}).cost);
  EXPECT_THROW(ranks.evaluate(EvaluatorId::kOod, {{}}), std::runtime_error);  // the job has none
  EXPECT_EQ(ranks.rounds(), 2);  // the refused round was not sent
}

}  // namespace
}  // namespace smc::tune
