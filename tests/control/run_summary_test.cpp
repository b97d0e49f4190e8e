// The closed-loop summaries: JSON round trips, the keys docs/formats.md lists, and the old
// `saturation_fraction` key still read.
#include "smc/control/run_summary.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace smc::control {
namespace {

RunSummary example_run() {
  RunSummary r;
  r.controller = "abnftsmc";
  r.rms_error_rad = 0.00217;
  r.max_error_rad = 0.00566;
  r.tv_cmd_rad_per_s = 1.009;
  r.mean_abs_torque_nm = 1.032;
  r.pwm_saturation_fraction = 0.002;
  r.converter_saturation_fraction = 0.003;
  r.time_to_band_s = 0.25;
  r.joints.push_back({"shoulder", 0.003, 0.006, 1.2, 1.5, 0.004, 0.001});
  r.gains = "tune/gains/cool3-abnftsmc.gains.yaml";
  return r;
}

TEST(RunSummary, CompareRoundTripsThroughJson) {
  CompareSummary c;
  c.controllers = {example_run(), example_run()};
  c.controllers[1].controller = "tdc";
  c.controllers[1].gains = "defaults";
  c.controllers[1].diverged = true;
  c.robot = "preset:cool3";
  c.payload_scale = 1.5;
  c.trajectory = "multisine";
  c.duration_s = 10.0;
  c.seed = 1001;
  c.latency_s = 0.003;
  c.position_noise_rad = 0.0005;
  const nlohmann::json j = c;
  EXPECT_TRUE(j["controllers"][0].contains("pwm_saturation_fraction"));
  EXPECT_FALSE(j["controllers"][0].contains("saturation_fraction"));
  const CompareSummary back = j.get<CompareSummary>();
  ASSERT_EQ(back.controllers.size(), 2u);
  EXPECT_EQ(back.controllers[1].controller, "tdc");
  EXPECT_TRUE(back.controllers[1].diverged);
  EXPECT_EQ(back.controllers[0].joints.at(0).name, "shoulder");
  EXPECT_DOUBLE_EQ(back.controllers[0].joints[0].pwm_saturation_fraction, 0.004);
  EXPECT_EQ(back.seed, 1001);
  EXPECT_EQ(nlohmann::json(back), j);
}

TEST(RunSummary, SimulateFlattensTheRunAndOmitsAMissingPlot) {
  SimulateSummary s{example_run(), "preset:cool3", 1.5, "steps",  0.002,
                    "dynamic",     0.003,          0.1, "cl.csv", ""};
  s.run.gains.clear();
  const nlohmann::json j = s;
  EXPECT_EQ(j["controller"], "abnftsmc");
  EXPECT_FALSE(j.contains("plot"));
  EXPECT_FALSE(j.contains("gains"));
  EXPECT_EQ(j["converter_lookahead_s"], 0.003);
  EXPECT_EQ(nlohmann::json(j.get<SimulateSummary>()), j);
}

TEST(RunSummary, ReadsTheOldSaturationKeyAndRefusesAMissingOne) {
  nlohmann::json j = example_run();
  j["saturation_fraction"] = j["pwm_saturation_fraction"];
  j.erase("pwm_saturation_fraction");
  EXPECT_DOUBLE_EQ(j.get<RunSummary>().pwm_saturation_fraction, 0.002);
  j.erase("saturation_fraction");
  EXPECT_THROW(j.get<RunSummary>(), nlohmann::json::exception);
}

}  // namespace
}  // namespace smc::control
