// The closed loop on the simulated arm: the documented default gains on the default scenario,
// the metrics, and the refusal of bad controller names, gains and gain files.
#include "smc/control/closed_loop.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "smc/common/error.h"
#include "smc/control/gains_file.h"

namespace smc::control {
namespace {

// The default scenario of `smc simulate --robot cool3 --controller NAME`: +50% payload the
// controllers do not know, multi-sine of 0.4 rad at 0.25, 0.6 and 1.3 Hz for 10 s.
ClosedLoopMetrics run_default(const std::string& name, const GainSet& gains = {}) {
  const plant::RobotDescription nominal = plant::load_robot("cool3");
  plant::RobotDescription actual = nominal;
  plant::RobotOverrides scale;
  scale.payload_scale = 1.5;
  scale.apply(actual);
  const plant::PlantModel model(actual);
  const auto traj = plant::make_multisine(
      {nominal.home_rad, std::vector<double>(3, 0.4), {0.25, 0.6, 1.3}, 10.0, 0.5});
  auto controller = make_controller(name, nominal, gains, 0.002);
  const ConverterParams conv = make_converter(nominal, ConverterKind::kDynamic, 0.003);
  return run_closed_loop(model, *controller, conv, *traj, {}).metrics;
}

// The documented default gains (chosen by hand) on the default scenario: every controller
// runs, and ABNFTSMC-TDE stays within the claim's 0.5× of kinematic control. Which controller
// is best is a question for tuned gains, each tuned the same way: tests/tune/seed_claim_test.cpp.
TEST(ClosedLoop, DefaultGainsOnCool3) {
  std::map<std::string, ClosedLoopMetrics> m;
  for (const std::string& name : controller_names()) {
    m[name] = run_default(name);
    std::printf("[ info ] %-16s rms %7.2f mrad  max %7.2f mrad  TV %6.3f rad/s  pwm sat %5.2f%%\n",
                name.c_str(), 1e3 * m[name].rms_error_rad, 1e3 * m[name].max_error_rad,
                m[name].tv_cmd_rad_per_s, 100 * m[name].pwm_saturation_fraction);
    EXPECT_FALSE(m[name].diverged) << name;
  }
  // The servos can follow the trajectory: PWM saturated under 5% of the time.
  EXPECT_LT(m["kinematic"].pwm_saturation_fraction, 0.05);
  EXPECT_LT(m["abnftsmc"].pwm_saturation_fraction, 0.05);
  EXPECT_LE(m["abnftsmc"].rms_error_rad, 0.5 * m["kinematic"].rms_error_rad);
}

// TDE alignment (docs/control.md, "TDE alignment"): with M̄ = 0.02 kg·m² on every joint —
// 0.4 to 0.9 × the nominal M_ii at home, where the textbook pairing chatters — TDC and
// ABNFTSMC with their default gains track within 6 mrad RMS with a goal total variation under
// 4 rad/s at the default loop delay (2 ms assumed bus latency + one 1 ms firmware tick), and
// 1 ms more stated delay keeps them there; pairing with the last period's torque
// (tde_delay_s = 0) chatters. TDC with M̄ at the nominal M_ii itself (q̈ filter 10 Hz) too.
TEST(TdeAlignment, LargeMBarTracksWithoutChattering) {
  const std::vector<double> nominal_mii{0.0494, 0.0763, 0.0231};  // mass_matrix at home, cool3
  struct Case {
    const char* controller;
    GainSet gains;
    bool chatter_expected;
  };
  const std::vector<Case> cases = {
      {"tdc", {{"m_bar", {0.02}}}, false},
      {"abnftsmc", {{"m_bar", {0.02}}}, false},
      {"tdc", {{"m_bar", {0.02}}, {"tde_delay_s", {0.004}}}, false},
      {"abnftsmc", {{"m_bar", {0.02}}, {"tde_delay_s", {0.004}}}, false},
      {"tdc", {{"m_bar", nominal_mii}, {"accel_filter_hz", {10.0}}}, false},
      {"tdc", {{"m_bar", {0.02}}, {"tde_delay_s", {0.0}}}, true},
      {"abnftsmc", {{"m_bar", {0.02}}, {"tde_delay_s", {0.0}}}, true},
  };
  for (const Case& c : cases) {
    const ClosedLoopMetrics m = run_default(c.controller, c.gains);
    std::string what = c.controller;
    for (const auto& [k, v] : c.gains) what += " " + k + "=" + std::to_string(v[0]);
    std::printf("[ info ] %-60s rms %6.2f mrad  TV %6.2f rad/s\n", what.c_str(),
                1e3 * m.rms_error_rad, m.tv_cmd_rad_per_s);
    EXPECT_FALSE(m.diverged) << what;
    if (c.chatter_expected) {
      EXPECT_GT(m.tv_cmd_rad_per_s, 15.0) << what;
    } else {
      EXPECT_LE(m.rms_error_rad, 0.006) << what;
      EXPECT_LE(m.tv_cmd_rad_per_s, 4.0) << what;
    }
  }
}

TEST(Metrics, KnownSignals) {
  std::vector<ClosedLoopRecord> records;
  for (int k = 0; k <= 100; ++k) {
    ClosedLoopRecord r;
    r.time_s = 0.01 * k;
    r.reference_rad = JointVectord::Zero(1);
    r.position_rad = JointVectord::Constant(1, k % 2 ? 0.002 : -0.002);  // |e| = 2 mrad throughout
    r.goal_rad = JointVectord::Constant(1, k % 2 ? 0.1 : 0.0);  // jumps 0.1 rad every period
    r.motor_torque_nm = JointVectord::Constant(1, -0.5);
    r.duty = JointVectord::Constant(1, k < 10 ? 1.0 : 0.2);
    r.converter_saturated.setZero(1);
    records.push_back(r);
  }
  const ClosedLoopMetrics m = compute_metrics(records, {1.0}, 0.01);
  EXPECT_NEAR(m.rms_error_rad, 0.002, 1e-15);
  EXPECT_NEAR(m.max_error_rad, 0.002, 1e-15);
  EXPECT_NEAR(m.tv_cmd_rad_per_s, 100 * 0.1 / 1.0, 1e-9);
  EXPECT_NEAR(m.mean_abs_torque_nm, 0.5, 1e-15);
  EXPECT_NEAR(m.pwm_saturation_fraction, 10.0 / 101.0, 1e-15);
  EXPECT_DOUBLE_EQ(m.time_to_band_s, 0.0);
}

std::string controller_error(const std::string& name, const GainSet& gains, double period = 0.002) {
  try {
    make_controller(name, plant::load_robot("cool3"), gains, period);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(BadControllerInput, NamesGainsAndConstraints) {
  EXPECT_NE(controller_error("pid", {}).find("unknown controller 'pid'"), std::string::npos);
  EXPECT_NE(controller_error("abnftsmc", {{"gamma2", {2.3}}}).find("gamma2[0] = 2.3"),
            std::string::npos);
  EXPECT_NE(controller_error("abnftsmc", {{"gamma1", {1.2}}}).find("gamma1 > gamma2"),
            std::string::npos);
  EXPECT_NE(controller_error("abnftsmc", {{"lambda1", {-1.0}}}).find("lambda1[0]"),
            std::string::npos);
  EXPECT_NE(controller_error("abnftsmc", {{"k_r", {1.0, 2.0}}}).find("expected 1 or 3"),
            std::string::npos);
  EXPECT_NE(controller_error("abnftsmc", {{"lamda1", {1.0}}}).find("unknown gain 'lamda1'"),
            std::string::npos);
  EXPECT_NE(controller_error("ntsm-tde", {{"gamma", {2.0}}}).find("1 < gamma < 2"),
            std::string::npos);
  EXPECT_NE(controller_error("tdc", {{"m_bar", {0.0}}}).find("m_bar[0] = 0, expected > 0"),
            std::string::npos);
  EXPECT_NE(controller_error("smc", {{"phi", {0.0}}}).find("phi[0]"), std::string::npos);
  EXPECT_NE(controller_error("tdc", {}, 0.0).find("control period"), std::string::npos);
  EXPECT_EQ(controller_error("abnftsmc", {{"gamma2", {1.2}}, {"gamma1", {1.3}}}), "");
}

TEST(GainFile, RoundTripAndRefusals) {
  GainFile f;
  f.controller = "abnftsmc";
  f.control_period_s = 0.004;
  f.joint_names = {"a", "b"};
  f.gains = {{"lambda1", {1.5}}, {"m_bar", {0.01, 0.02}}};
  f.converter_kind = ConverterKind::kStatic;
  const GainFile back = parse_gain_file(format_gain_file(f), "g.yaml");
  EXPECT_EQ(back.controller, "abnftsmc");
  EXPECT_EQ(back.control_period_s, 0.004);
  EXPECT_EQ(back.joint_names, f.joint_names);
  EXPECT_EQ(back.gains, f.gains);
  ASSERT_TRUE(back.converter_kind);
  EXPECT_EQ(*back.converter_kind, ConverterKind::kStatic);
  auto error = [](const std::string& text) -> std::string {
    try {
      parse_gain_file(text, "g.yaml");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("schema: smc-gains/9\ncontroller: tdc\n").find("g.yaml:1: schema"),
            std::string::npos);
  EXPECT_NE(error("schema: smc-gains/1\ncontroller: pid\n")
                .find("g.yaml:2: controller: unknown controller"),
            std::string::npos);
  EXPECT_NE(error("schema: smc-gains/1\ncontroller: tdc\ngains: {kp: abc}\n")
                .find("gains.kp: expected a number"),
            std::string::npos);
  EXPECT_NE(
      error("schema: smc-gains/1\ncontroller: tdc\ngains: {gamma2: 1.5}\n").find("unknown gain"),
      std::string::npos);
  EXPECT_NE(error("schema: smc-gains/1\ncontroller: tdc\ncontrol_period_s: -1\n")
                .find("control_period_s"),
            std::string::npos);
  EXPECT_NE(error("schema: smc-gains/1\ncontroller: tdc\ngains: [1, 2\n").find("malformed YAML"),
            std::string::npos);
  // A gain named by a sequence, not a name: the field says where, not yaml-cpp's words.
  const std::string sequence_key =
      error("schema: smc-gains/1\ncontroller: tdc\ngains: {[kp]: 1}\n");
  EXPECT_NE(sequence_key.find("g.yaml:3: gains"), std::string::npos) << sequence_key;
  EXPECT_EQ(sequence_key.find("yaml-cpp"), std::string::npos) << sequence_key;
}

// A stamp keeps the file's line ending: a CRLF file gets a CRLF checksum line, and checks.
TEST(GainFile, StampKeepsTheLineEnding) {
  GainFile f;
  f.controller = "tdc";
  f.joint_names = {"a"};
  f.gains = {{"kp", {100.0}}};
  std::string crlf;
  for (const char c : format_gain_file(f)) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  const std::string stamped = restamp_gain_file(crlf);
  EXPECT_EQ(stamped.find("\r\n") == std::string::npos, false);
  size_t bare_lf = 0;
  for (size_t i = 0; i < stamped.size(); ++i)
    bare_lf += stamped[i] == '\n' && (i == 0 || stamped[i - 1] != '\r');
  EXPECT_EQ(bare_lf, 0u) << stamped;
  EXPECT_TRUE(parse_gain_file(stamped, "g.yaml").has_checksum);
  // and an LF file stays LF
  const std::string lf = restamp_gain_file(format_gain_file(f));
  EXPECT_EQ(lf.find('\r'), std::string::npos);
  EXPECT_TRUE(parse_gain_file(lf, "g.yaml").has_checksum);
  // A stamped LF file converted to CRLF (git's autocrlf), or given a BOM, still checks: the
  // checksum reads the lines as LF without a BOM. An edit of a value still fails.
  std::string converted;
  for (const char c : lf) {
    if (c == '\n') converted += '\r';
    converted += c;
  }
  EXPECT_EQ(gain_file_checksum(converted), gain_file_checksum(lf));
  EXPECT_TRUE(parse_gain_file(converted, "g.yaml").has_checksum);
  EXPECT_TRUE(parse_gain_file("\xEF\xBB\xBF" + lf, "g.yaml").has_checksum);
  std::string edited = lf;
  edited.replace(edited.find("100"), 3, "101");
  EXPECT_THROW(parse_gain_file(edited, "g.yaml"), InputError);
}

}  // namespace
}  // namespace smc::control
