// The seed's claim, tuned against tuned: every controller's shipped gain file (tune/gains/,
// from tune/batches/cool3.yaml: the same scenarios, the same budget per tuned gain) scored on
// the batch's out-of-distribution set — payload ×2, 5 ms bus latency, friction ×1.6, noise ×3,
// quintic paths through random waypoints, none of which the tuner saw. Asserted: the claim's
// target for ABNFTSMC-TDE (≤ 0.05× kinematic control's RMS error) and that no tuned
// controller diverges; the ranking is printed and documented as it comes out, not asserted
// (docs/tune.md, "Every controller, tuned the same way").
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "smc/control/gains_file.h"
#include "smc/tune/batch.h"
#include "smc/tune/evaluator.h"
#include "smc/tune/scenario.h"

namespace smc::tune {
namespace {

TEST(SeedClaim, TunedAbnftsmcOnOutOfDistributionScenariosAgainstEveryTunedBaseline) {
  const auto jobs = load_batch(std::string(SMC_SOURCE_DIR) + "/tune/batches/cool3.yaml");
  ASSERT_FALSE(jobs.empty());
  const TuneJob& job = jobs[0];
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::vector<Scenario> ood =
      draw_ood_scenarios(job.scenarios, job.ood, robot.arm.dof(), job.scenario_seed + 104729);
  ASSERT_EQ(ood.size(), 8u);
  const Evaluator kinematic(robot, "kinematic", ood, job.weights, 0.002, 2);
  const double kin_rms = kinematic.evaluate({}).rms_error_rad;
  // The in-distribution held-out set too, for the table of docs/tune.md (printed only).
  const std::vector<Scenario> holdout = draw_scenarios(
      job.scenarios, robot.arm.dof(), job.holdout_scenarios, job.scenario_seed + 7919);
  const double kin_holdout =
      Evaluator(robot, "kinematic", holdout, job.weights, 0.002, 2).evaluate({}).rms_error_rad;
  struct Row {
    std::string controller;
    Evaluation e, in;
  };
  std::vector<Row> rows;
  for (const TuneJob& j : jobs) {
    const control::GainFile f = control::load_gain_file(std::string(SMC_SOURCE_DIR) +
                                                        "/tune/gains/" + j.name + ".gains.yaml");
    ASSERT_EQ(f.controller, j.controller);
    const Evaluator ev(robot, j.controller, ood, j.weights, f.control_period_s, 2,
                       j.assumed_latency_s);
    const Evaluator in(robot, j.controller, holdout, j.weights, f.control_period_s, 2,
                       j.assumed_latency_s);
    rows.push_back({j.controller, ev.evaluate(f.gains), in.evaluate(f.gains)});
  }
  std::sort(rows.begin(), rows.end(),
            [](const Row& a, const Row& b) { return a.e.rms_error_rad < b.e.rms_error_rad; });
  std::printf("[ info ] out of distribution, 8 scenarios: kinematic %.2f mrad\n", 1e3 * kin_rms);
  for (const Row& r : rows) {
    std::printf(
        "[ info ]   %-16s RMS %6.2f mrad (%.3f× kinematic), max %6.2f mrad, TV %5.2f "
        "rad/s, PWM saturated %4.1f%%, cost %.5f\n",
        r.controller.c_str(), 1e3 * r.e.rms_error_rad, r.e.rms_error_rad / kin_rms,
        1e3 * r.e.max_error_rad, r.e.tv_cmd_rad_per_s, 100 * r.e.saturation_fraction, r.e.cost);
    EXPECT_EQ(r.e.diverged, 0) << r.controller;
  }
  const auto abn = std::find_if(rows.begin(), rows.end(),
                                [](const Row& r) { return r.controller == "abnftsmc"; });
  ASSERT_NE(abn, rows.end());
  EXPECT_LE(abn->e.rms_error_rad, 0.05 * kin_rms);
  std::printf("[ info ] best: %s\n", rows.front().controller.c_str());
  std::printf("[ info ] in distribution, %zu held-out scenarios: kinematic %.2f mrad\n",
              holdout.size(), 1e3 * kin_holdout);
  for (const Row& r : rows) {
    std::printf(
        "[ info ]   %-16s RMS %6.2f mrad, max %6.2f mrad, TV %5.2f rad/s, PWM saturated "
        "%4.1f%%, cost %.5f\n",
        r.controller.c_str(), 1e3 * r.in.rms_error_rad, 1e3 * r.in.max_error_rad,
        r.in.tv_cmd_rad_per_s, 100 * r.in.saturation_fraction, r.in.cost);
  }
}

}  // namespace
}  // namespace smc::tune
