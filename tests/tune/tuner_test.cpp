// Tuning: the search space only produces admissible gains, scenarios are seeded, the result
// does not depend on the thread count, and a checkpoint replays finished evaluations.
#include "smc/tune/tuner.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include "smc/common/hash.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "smc/common/error.h"
#include "smc/tune/batch.h"

namespace smc::tune {
namespace {

TEST(Parametrization, EveryPointOfTheBoxGivesAdmissibleGains) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  std::mt19937_64 rng(5);
  for (const char* name : {"abnftsmc", "ntsm-tde", "tdc", "smc", "pd-gravity", "computed-torque"}) {
    const Parametrization p(name, robot);
    for (int k = 0; k < 200; ++k) {
      std::vector<double> u(p.dimension());
      for (double& x : u) x = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
      if (k == 0) std::fill(u.begin(), u.end(), 0.0);
      if (k == 1) std::fill(u.begin(), u.end(), 1.0);
      EXPECT_NO_THROW(control::make_controller(name, robot, p.gains(u), 0.002)) << name;
    }
    // The default point reproduces the documented defaults.
    const control::GainSet d = control::default_gains(name, robot);
    const control::GainSet back = p.gains(p.default_point());
    for (const auto& [gain, values] : d) {
      for (size_t i = 0; i < values.size(); ++i) {
        EXPECT_NEAR(back.at(gain)[std::min(i, back.at(gain).size() - 1)], values[i],
                    1e-9 * std::abs(values[i]) + 1e-12)
            << name << " " << gain;
      }
    }
  }
  EXPECT_THROW(Parametrization("kinematic", robot), std::invalid_argument);
}

// The out-of-distribution set: outside the training ranges, fixed as stated, another class
// of trajectory, seeded.
TEST(Scenarios, OutOfDistributionSetIsOutsideTheTrainingRanges) {
  const ScenarioSpec spec;
  const OodSpec ood;
  const auto a = draw_ood_scenarios(spec, ood, 3, 5), b = draw_ood_scenarios(spec, ood, 3, 5);
  ASSERT_EQ(a.size(), 8u);
  const plant::RobotDescription robot = plant::load_robot("cool3");
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].payload_scale, 2.0);
    EXPECT_GT(a[i].payload_scale, spec.payload_scale_max);
    EXPECT_EQ(a[i].latency_s, 0.005);
    EXPECT_GT(a[i].latency_s, spec.latency_max_s);
    EXPECT_GT(a[i].friction_scale, spec.friction_scale_max);
    EXPECT_DOUBLE_EQ(a[i].position_noise_rad, 3.0 * spec.position_noise_rad);
    EXPECT_EQ(a[i].trajectory, "quintic");
    // A quintic through random waypoints within the amplitude, from home back to home.
    const auto t = scenario_trajectory(robot, a[i]);
    const auto tb = scenario_trajectory(robot, b[i]);
    plant::TrajectorySample s0, s1, mid, mid_b;
    t->sample(0.0, s0);
    t->sample(t->duration_s(), s1);
    t->sample(0.5 * t->duration_s() + 0.3, mid);
    tb->sample(0.5 * t->duration_s() + 0.3, mid_b);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(s0.position_rad[j], robot.home_rad[j], 1e-12);
      EXPECT_NEAR(s1.position_rad[j], robot.home_rad[j], 1e-12);
      EXPECT_LE(std::abs(mid.position_rad[j] - robot.home_rad[j]), spec.amplitude_rad + 1e-12);
      EXPECT_EQ(mid.position_rad[j], mid_b.position_rad[j]);  // seeded
    }
  }
  EXPECT_NE(a[0].torque_constant_scale, a[1].torque_constant_scale);  // still drawn
  OodSpec none;
  none.count = 0;
  EXPECT_TRUE(draw_ood_scenarios(spec, none, 3, 5).empty());
  OodSpec bad;
  bad.trajectory = "multisine";
  EXPECT_THROW(draw_ood_scenarios(spec, bad, 3, 5), std::invalid_argument);
}

TEST(Scenarios, SeededAndWithinTheirRanges) {
  ScenarioSpec spec;
  const auto a = draw_scenarios(spec, 3, 16, 9), b = draw_scenarios(spec, 3, 16, 9);
  const auto c = draw_scenarios(spec, 3, 16, 10);
  ASSERT_EQ(a.size(), 16u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].payload_scale, b[i].payload_scale);
    EXPECT_EQ(a[i].torque_constant_scale, b[i].torque_constant_scale);
    EXPECT_GE(a[i].payload_scale, spec.payload_scale_min);
    EXPECT_LE(a[i].payload_scale, spec.payload_scale_max);
    EXPECT_GE(a[i].latency_s, spec.latency_min_s);
    EXPECT_LE(a[i].latency_s, spec.latency_max_s);
  }
  EXPECT_NE(a[0].payload_scale, c[0].payload_scale);
  spec.payload_scale_max = 0.5;
  EXPECT_THROW(draw_scenarios(spec, 3, 1, 1), std::invalid_argument);
}

// The draw without identifications, as it was before the joint model (the shipped batches and
// their gain files depend on it staying so).
TEST(Scenarios, WithoutIdentificationsKAndRAreDrawnIndependentlyAsBefore) {
  ScenarioSpec spec;
  spec.torque_constant_rel_std = 0.04;
  spec.resistance_rel_std = 0.02;
  const auto a = draw_scenarios(spec, 3, 4, 11);
  spec.identified_spread.assign(3, std::nullopt);  // no joint identified: the same draws
  const auto b = draw_scenarios(spec, 3, 4, 11);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (size_t i = 0; i < a.size(); ++i) {
    // The order of draws: payload, friction, then k_t and R per joint, latency, frequencies.
    std::uniform_real_distribution<double>(spec.payload_scale_min, spec.payload_scale_max)(rng);
    std::uniform_real_distribution<double>(spec.friction_scale_min, spec.friction_scale_max)(rng);
    for (size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(a[i].torque_constant_scale[j], std::max(0.5, 1.0 + 0.04 * normal(rng)));
      EXPECT_EQ(a[i].resistance_scale[j], std::max(0.5, 1.0 + 0.02 * normal(rng)));
      EXPECT_EQ(b[i].torque_constant_scale[j], a[i].torque_constant_scale[j]);
      EXPECT_EQ(b[i].resistance_scale[j], a[i].resistance_scale[j]);
    }
    std::uniform_real_distribution<double>(spec.latency_min_s, spec.latency_max_s)(rng);
    for (size_t k = 0; k < spec.frequencies_hz.size(); ++k)
      std::uniform_real_distribution<double>(1.0 - spec.frequency_jitter,
                                             1.0 + spec.frequency_jitter)(rng);
  }
}

// An identified joint draws α = k_t/R and β = k_t²/R from a bivariate normal: over many
// scenarios their means, deviations and correlation are the identification's (within sampling
// error and the ±3σ truncation, which shrinks a deviation by about 1.3%).
TEST(Scenarios, AnIdentifiedJointDrawsTorquePerVoltAndBackEmfDampingJointly) {
  for (const double rho : {0.93, -0.6, 0.0}) {
    ScenarioSpec spec;
    spec.identified_spread = {MotorConstantSpread{0.05, 0.08, rho}, std::nullopt};
    const int n = 20000;
    const auto draws = draw_scenarios(spec, 2, n, 5);
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    double kt_r_corr_num = 0;
    for (const Scenario& s : draws) {
      const double kt = s.torque_constant_scale[0], r = s.resistance_scale[0];
      ASSERT_GT(kt, 0.0);
      ASSERT_GT(r, 0.0);
      const double alpha = kt / r, beta = kt * kt / r;
      ASSERT_LE(std::abs(alpha - 1.0), 3 * 0.05 + 1e-12);  // truncated at ±3σ
      ASSERT_LE(std::abs(beta - 1.0), 3 * 0.08 + 1e-12);
      EXPECT_NEAR(beta / alpha, kt, 1e-12);  // k_t = β/α, R = β/α²
      EXPECT_NEAR(beta / (alpha * alpha), r, 1e-12);
      sa += alpha;
      sb += beta;
      saa += alpha * alpha;
      sbb += beta * beta;
      sab += alpha * beta;
      kt_r_corr_num += (s.torque_constant_scale[1] - 1.0) * (s.resistance_scale[1] - 1.0);
    }
    const double ma = sa / n, mb = sb / n;
    const double va = saa / n - ma * ma, vb = sbb / n - mb * mb, cab = sab / n - ma * mb;
    EXPECT_NEAR(ma, 1.0, 4 * 0.05 / std::sqrt(n)) << "rho " << rho;
    EXPECT_NEAR(mb, 1.0, 4 * 0.08 / std::sqrt(n)) << "rho " << rho;
    EXPECT_NEAR(std::sqrt(va) / 0.05, 1.0, 0.03) << "rho " << rho;
    EXPECT_NEAR(std::sqrt(vb) / 0.08, 1.0, 0.03) << "rho " << rho;
    EXPECT_NEAR(cab / std::sqrt(va * vb), rho, 0.02) << "rho " << rho;
    // The joint without an identification keeps independent k_t and R (3% each).
    EXPECT_NEAR(kt_r_corr_num / n / (0.03 * 0.03), 0.0, 0.05) << "rho " << rho;
  }
  ScenarioSpec bad;
  bad.identified_spread = {MotorConstantSpread{0.05, 0.08, 0.5}};
  EXPECT_THROW(draw_scenarios(bad, 2, 1, 1), std::invalid_argument);  // one entry, two joints
  bad.identified_spread = {MotorConstantSpread{0.05, 0.08, 1.5}, std::nullopt};
  EXPECT_THROW(draw_scenarios(bad, 2, 1, 1), std::invalid_argument);
}

TuneSummary small_run(int threads, const std::string& checkpoint = "") {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  ScenarioSpec spec;
  spec.duration_s = 1.5;
  const auto scenarios = draw_scenarios(spec, 3, 3, 4);
  const Evaluator ev(robot, "abnftsmc", scenarios, CostWeights{}, 0.002, threads);
  const Parametrization space("abnftsmc", robot);
  TuneOptions o;
  o.global_evaluations = 6;
  o.local_evaluations = 5;
  o.seed = 3;
  o.checkpoint_path = checkpoint;
  return tune(space, ev, o);
}

TEST(Tuner, SameSeedSameGainsWhateverTheThreadCount) {
  const TuneSummary one = small_run(1), two = small_run(2);
  EXPECT_EQ(one.best_point, two.best_point);
  EXPECT_EQ(one.best_cost, two.best_cost);
  EXPECT_EQ(one.best_gains, two.best_gains);
  EXPECT_LT(one.best_cost, one.default_cost);
}

// The parallel evaluation shares the plant models and trajectories between threads (read
// only) and sums the costs in scenario order: more threads than cores, evaluated from two
// caller threads at once, give bit-identical results. Under ThreadSanitizer (preset tsan)
// this is the race check of the parallel tuner.
TEST(Evaluator, ParallelEvaluationsEqualTheSerialOneBitForBit) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  ScenarioSpec spec;
  spec.duration_s = 0.6;
  const auto scenarios = draw_scenarios(spec, 3, 5, 11);
  const Evaluator serial(robot, "abnftsmc", scenarios, CostWeights{}, 0.002, 1);
  const Evaluator parallel(robot, "abnftsmc", scenarios, CostWeights{}, 0.002, 4);
  const control::GainSet gains = control::default_gains("abnftsmc", robot);
  const Evaluation expected = serial.evaluate(gains);
  Evaluation a, b;
  std::thread other([&] { b = parallel.evaluate(gains); });
  a = parallel.evaluate(gains);
  other.join();
  for (const Evaluation& e : {a, b}) {
    EXPECT_EQ(e.cost, expected.cost);
    EXPECT_EQ(e.rms_error_rad, expected.rms_error_rad);
    EXPECT_EQ(e.diverged, expected.diverged);
  }
}

// A progress callback that throws stops the run there, in every stage and with the
// callback's own exception (NLopt turns an objective's exception into a forced stop that
// GN_CRS2_LM does not heed: the run went on to its budget, and wrote its gains, before).
TEST(Tuner, AnExceptionFromTheProgressCallbackStopsTheRun) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const Parametrization space("abnftsmc", robot);
  struct Stop : std::runtime_error {
    Stop() : std::runtime_error("stopped by the caller") {}
  };
  for (const int stop_at : {3, 12}) {  // in the global stage, in the local stage
    for (const int starts : {1, 3}) {
      int evaluated = 0;
      const BatchObjective bowl = [&](const std::vector<std::vector<double>>& points) {
        std::vector<Evaluation> out;
        for (const auto& x : points) {
          ++evaluated;
          double c = 0.0;
          for (const double v : x) c += (v - 0.3) * (v - 0.3);
          out.push_back({c, 0.0, 0.0, 0.0, 0.0, 0});
        }
        return out;
      };
      TuneOptions o;
      o.global_evaluations = 8;
      o.local_evaluations = 12;
      o.local_starts = starts;
      int last = 0;
      const auto progress = [&](const TuneProgress& p) {
        last = p.evaluation;
        if (p.evaluation == stop_at) throw Stop();
      };
      EXPECT_THROW(tune(space, bowl, o, progress), Stop) << stop_at << " " << starts;
      EXPECT_EQ(last, stop_at) << "evaluations went on after the stop";
      EXPECT_LE(evaluated, stop_at + 8) << "at most the stopped round was evaluated";
    }
  }
}

int checkpoint_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  return lines;
}

TEST(Tuner, CheckpointReplaysFinishedEvaluations) {
  const auto path = std::filesystem::temp_directory_path() / "smc_tuner_checkpoint.jsonl";
  std::filesystem::remove(path);
  const TuneSummary first = small_run(2, path.string());
  // A fresh run takes nothing from the checkpoint (points the optimiser asks for twice are
  // repeats, not checkpoint hits); the file holds one line per distinct point.
  EXPECT_EQ(first.from_checkpoint, 0);
  const int lines = checkpoint_lines(path);
  EXPECT_LE(lines, first.evaluations);
  // A truncated last line (a kill during the write) is ignored; the rest is replayed.
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 5);
  const TuneSummary second = small_run(2, path.string());
  EXPECT_EQ(second.best_gains, first.best_gains);
  EXPECT_EQ(second.best_cost, first.best_cost);
  EXPECT_EQ(second.from_checkpoint, lines - 1);
  EXPECT_EQ(checkpoint_lines(path), lines);
  std::filesystem::remove(path);
}

TEST(Tuner, ACheckpointLineThatFailsItsCheckIsRefusedNotAdopted) {
  const auto path = std::filesystem::temp_directory_path() / "smc_tuner_checkpoint_bad.jsonl";
  std::filesystem::remove(path);
  small_run(2, path.string());
  std::vector<std::string> lines;
  {
    std::ifstream in(path);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_GE(lines.size(), 3u);
  auto rewrite = [&](const std::vector<std::string>& ls) {
    std::ofstream out(path, std::ios::trunc);
    for (const auto& l : ls) out << l << "\n";
  };
  auto refusal = [&]() -> std::string {
    try {
      small_run(2, path.string());
    } catch (const smc::InputError& e) {
      return e.what();
    }
    return "";
  };
  // A cost lowered by hand (the check no longer matches): refused, naming the line.
  std::vector<std::string> edited = lines;
  const size_t at = edited[1].find("\"cost\":");
  ASSERT_NE(at, std::string::npos);
  edited[1].replace(at, 7, "\"cost\":0.0,\"was\":");
  rewrite(edited);
  std::string why = refusal();
  EXPECT_NE(why.find(path.string() + ":2: its integrity check fails"), std::string::npos) << why;
  // A negative cost with a matching check (someone recomputed it): refused by its value.
  nlohmann::json j = nlohmann::json::parse(lines[0]);
  j["cost"] = -1.0;
  j.erase("check");
  j["check"] = smc::fnv1a64_label(smc::fnv1a64(j.dump()));
  edited = lines;
  edited[0] = j.dump();
  rewrite(edited);
  why = refusal();
  EXPECT_NE(why.find(":1: cost -1 (expected finite and >= 0)"), std::string::npos) << why;
  // Garbage in the middle (not a kill's cut-short last line): refused.
  edited = lines;
  edited[1] = "{\"x\": [1, 2";
  rewrite(edited);
  EXPECT_NE(refusal().find(":2: not a checkpoint line"), std::string::npos);
  // The untouched file is replayed.
  rewrite(lines);
  EXPECT_EQ(refusal(), "");
  std::filesystem::remove(path);
}

TEST(Tuner, AKillCutShortLineIsDroppedBeforeAppending) {
  const auto path = std::filesystem::temp_directory_path() / "smc_tuner_checkpoint_cut.jsonl";
  std::filesystem::remove(path);
  const TuneSummary first = small_run(2, path.string());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 5);
  small_run(2, path.string());
  // Every line of the file is whole again: a third run reads it without refusing a line and
  // takes every distinct point from it.
  const TuneSummary third = small_run(2, path.string());
  EXPECT_EQ(third.best_cost, first.best_cost);
  EXPECT_EQ(third.from_checkpoint, checkpoint_lines(path));
  std::filesystem::remove(path);
}

TEST(Batch, RefusesBadFiles) {
  auto error = [](const std::string& text) -> std::string {
    const auto path = std::filesystem::temp_directory_path() / "smc_batch_test.yaml";
    std::ofstream(path) << text;
    try {
      load_batch(path.string());
    } catch (const smc::InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string head =
      "schema: smc-batch/1\njobs:\n  - {name: a, robot: cool3, controller: tdc";
  EXPECT_EQ(error(head + "}\n"), "");
  EXPECT_NE(error("schema: smc-batch/2\njobs: []\n").find("schema"), std::string::npos);
  EXPECT_NE(error(head + ", optimizer: {global: GN_NOPE}}\n").find("unknown NLopt algorithm"),
            std::string::npos);
  EXPECT_NE(
      error(head + ", optimizer: {global: LN_BOBYQA}}\n").find("not a derivative-free global"),
      std::string::npos);
  EXPECT_NE(error(head + ", scenarios: {payload_scale: [2, 1]}}\n").find("min <= max"),
            std::string::npos);
  EXPECT_NE(error(head + ", weights: {rms: -1}}\n").find("weights.rms"), std::string::npos);
  EXPECT_NE(error(head + ", colour: red}\n").find("jobs[0].colour: unknown field"),
            std::string::npos);
  EXPECT_NE(
      error(head + "}\n  - {name: a, robot: cool3, controller: smc}\n").find("duplicate job name"),
      std::string::npos);
}

}  // namespace
}  // namespace smc::tune
