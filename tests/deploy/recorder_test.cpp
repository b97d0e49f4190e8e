// `smc record --torque-off`: every servo's torque switched off and on again over the bus during
// the excitation, as `smc simulate --torque-off` does on the plant, the log saying so row for
// row; a joint that falls beyond its limits is caught. Lockstep on the virtual bus: exact and
// independent of the machine's load.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "benches.h"
#include "smc/common/error.h"
#include "smc/deploy/recorder.h"
#include "smc/dxl/control_table.h"
#include "smc/identify/whole_arm.h"

namespace smc::deploy {
namespace {

using test::LockstepBench;

RecorderOptions torque_off_options(std::vector<plant::TorqueOffInterval> off) {
  RecorderOptions o;
  o.port = "lockstep";
  o.excitation = "multisine";
  o.frequencies_hz = {0.3, 0.7, 1.3};
  o.duration_s = 4.0;
  o.amplitude_rad = 0.3;
  o.torque_off = std::move(off);
  return o;
}

bool in_interval(double t, const std::vector<plant::TorqueOffInterval>& off) {
  return plant::torque_off_at(off, t, "shoulder");
}

TEST(RecordTorqueOff, SwitchesEveryServoAndTheLogSaysSoRowForRow) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::vector<plant::TorqueOffInterval> off = {{2.0, 2.2}};
  const std::atomic<bool> stop{false};
  LockstepBench bench(robot);
  const RecordSummary r = run_record(robot, torque_off_options(off), stop, &bench.line);
  ASSERT_EQ(r.stop_reason, StopReason::kCompleted) << r.stop_message;
  const plant::ServoLog& log = r.log;
  ASSERT_EQ(log.size(), 801u);
  int off_rows = 0;
  double max_duty_off = 0.0, shoulder_duty_before = 0.0, error_before = 0.0, error_after = 0.0,
         fall = 0.0;
  for (size_t k = 1; k < log.size(); ++k) {
    const double t = log.time_s[k];
    const bool want_off = in_interval(t, off);
    off_rows += want_off;
    for (size_t j = 0; j < 3; ++j) {
      const plant::JointChannels& ch = log.joints[j];
      ASSERT_EQ(ch.torque_enable[k], want_off ? 0.0 : 1.0) << "row " << k << " joint " << j;
      const double error = std::abs(ch.position_rad[k] - ch.goal_rad[k]);
      // The firmware drives nothing once the write has arrived (a row later).
      if (want_off && in_interval(log.time_s[k - 1], off))
        max_duty_off = std::max(max_duty_off, std::abs(ch.duty[k]));
      if (j == 1 && t > 1.0 && t < 2.0) shoulder_duty_before += std::abs(ch.duty[k]) / 200.0;
      if (want_off) fall = std::max(fall, error);
      if (t > 1.0 && t < 2.0) error_before = std::max(error_before, error);
      if (t > 3.0) error_after = std::max(error_after, error);
    }
  }
  std::printf(
      "[ info ] torque off 2.0:2.2 s: %d rows, |duty| <= %.4f; the arm falls %.3f rad from "
      "its goals (%.3f before), %.3f rad from them 0.8 s after\n",
      off_rows, max_duty_off, fall, error_before, error_after);
  EXPECT_EQ(off_rows, 40);
  EXPECT_EQ(max_duty_off, 0.0);
  EXPECT_GT(shoulder_duty_before, 0.05);       // (it holds the payload with torque on)
  EXPECT_GT(fall, 5.0 * error_before);         // it fell
  EXPECT_LT(error_after, 2.0 * error_before);  // and follows its goals again
  // The servos end with torque on, holding.
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(bench.bus.plant().torque_enabled(j)) << j;

  // The same excitation with torque on throughout leaves β and b of each servo as one damping.
  LockstepBench on_bench(robot);
  const plant::ServoLog on = run_record(robot, torque_off_options({}), stop, &on_bench.line).log;
  const identify::WholeArmOptions wo;
  const identify::WholeArmInformation i_on =
      identify::whole_arm_information(robot, {on}, {"on"}, wo);
  const identify::WholeArmInformation i_off =
      identify::whole_arm_information(robot, {log}, {"off"}, wo);
  std::printf("[ info ] whole-arm information: rank %d of %d torque on, %d with 0.2 s off\n",
              i_on.rank, i_on.parameters, i_off.rank);
  EXPECT_GE(i_off.rank, i_on.rank + 3);
}

// One joint's torque off: the base yaw (no gravity load) coasts on its friction while the
// shoulder and the elbow keep following their goals; the log says so joint by joint, and it
// informs the base's damping apart from its back-EMF (one direction more than torque on).
TEST(RecordTorqueOff, TheBaseAloneCoastsWhileTheArmFollowsItsGoals) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::vector<plant::TorqueOffInterval> off = {{1.0, 1.6, {"base_yaw"}}};
  const std::atomic<bool> stop{false};
  LockstepBench bench(robot);
  const RecordSummary r = run_record(robot, torque_off_options(off), stop, &bench.line);
  ASSERT_EQ(r.stop_reason, StopReason::kCompleted) << r.stop_message;
  const plant::ServoLog& log = r.log;
  double base_duty = 0.0, arm_error_off = 0.0, arm_error_before = 0.0, base_error = 0.0;
  for (size_t k = 1; k < log.size(); ++k) {
    const double t = log.time_s[k];
    const bool base_off = plant::torque_off_at(off, t, "base_yaw");
    ASSERT_EQ(log.joints[0].torque_enable[k], base_off ? 0.0 : 1.0) << k;
    ASSERT_EQ(log.joints[1].torque_enable[k], 1.0) << k;
    ASSERT_EQ(log.joints[2].torque_enable[k], 1.0) << k;
    if (base_off && plant::torque_off_at(off, log.time_s[k - 1], "base_yaw")) {
      base_duty = std::max(base_duty, std::abs(log.joints[0].duty[k]));
      base_error =
          std::max(base_error, std::abs(log.joints[0].position_rad[k] - log.joints[0].goal_rad[k]));
    }
    for (size_t j = 1; j < 3; ++j) {
      const double e = std::abs(log.joints[j].position_rad[k] - log.joints[j].goal_rad[k]);
      if (base_off) arm_error_off = std::max(arm_error_off, e);
      if (t > 0.3 && t < 1.0) arm_error_before = std::max(arm_error_before, e);
    }
  }
  std::printf(
      "[ info ] the base alone off 1.0:1.6 s: its |duty| <= %.4f, %.3f rad from its goal; the "
      "arm %.3f rad from its goals (%.3f before)\n",
      base_duty, base_error, arm_error_off, arm_error_before);
  EXPECT_EQ(base_duty, 0.0);
  EXPECT_GT(base_error, 0.05);                       // it no longer follows
  EXPECT_LT(arm_error_off, 2.0 * arm_error_before);  // the arm still does: it does not fall
  LockstepBench on_bench(robot);
  const plant::ServoLog on = run_record(robot, torque_off_options({}), stop, &on_bench.line).log;
  const identify::WholeArmOptions wo;
  const int rank_on = identify::whole_arm_information(robot, {on}, {"on"}, wo).rank;
  const int rank_off = identify::whole_arm_information(robot, {log}, {"off"}, wo).rank;
  std::printf("[ info ] whole-arm information: rank %d torque on, %d with the base off\n", rank_on,
              rank_off);
  EXPECT_GE(rank_off, rank_on + 1);
}

// A torque-off interval too long for the arm: the shoulder falls to its limit. The recorder
// catches it there (goals where the arm is, torque on), stops, and the arm stays held.
TEST(RecordTorqueOff, AJointThatFallsBeyondItsLimitsIsCaughtWhereItIs) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::atomic<bool> stop{false};
  LockstepBench bench(robot);
  const RecordSummary r = run_record(robot, torque_off_options({{1.0, 3.5}}), stop, &bench.line);
  std::printf("[ info ] %s; %s\n", r.stop_message.c_str(), r.shutdown.c_str());
  EXPECT_EQ(r.stop_reason, StopReason::kJointLimit);
  EXPECT_NE(r.stop_message.find("joint shoulder fell to"), std::string::npos) << r.stop_message;
  EXPECT_NE(r.stop_message.find("caught there"), std::string::npos) << r.stop_message;
  EXPECT_NE(r.shutdown.find("holding"), std::string::npos) << r.shutdown;
  const plant::ServoLog& log = r.log;
  ASSERT_GT(log.size(), 200u);
  EXPECT_LT(log.time_s.back(), 2.0);
  EXPECT_EQ(log.metadata.at("stop"), "joint_limit");
  EXPECT_EQ(log.joints[1].torque_enable.back(), 0.0);
  double highest = -10.0;
  for (const double q : log.joints[1].position_rad) highest = std::max(highest, q);
  const double caught = log.joints[1].position_rad.back();
  EXPECT_GT(caught, 1.0);  // it fell from 0.4 rad toward its upper limit, 2 rad
  EXPECT_LT(highest, robot.arm.joints[1].upper_rad);
  // Torque is on: the shoulder brakes, short of its stop (caught at 6.9 rad/s, it travels 0.39
  // rad more, measured), and is held.
  double after = -10.0;
  for (int i = 0; i < 50; ++i) {
    bench.bus.advance_to(bench.bus.time_s() + 0.01);
    after = std::max(after, bench.bus.plant().measurement().position_rad[1]);
  }
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(bench.bus.plant().torque_enabled(j)) << j;
  const double held = bench.bus.plant().measurement().position_rad[1];
  std::printf("[ info ] last logged %.3f rad, at most %.3f rad after, held at %.3f rad\n", caught,
              after, held);
  EXPECT_LT(after, robot.arm.joints[1].upper_rad - 0.1);
  EXPECT_NEAR(held, caught, 0.2);
}

// Torque on in Operating Mode 3 resets Present Position into one turn [XM]: a joint that fell
// beyond it would be driven a turn away. The shoulder's encoder zero at 3500 ticks puts that
// turn's end at 0.913 rad, inside the URDF's 2 rad: the fall is caught before it, where torque
// on keeps the servo's count, and the emulator (which does the reset) holds the arm there.
TEST(RecordTorqueOff, TheTurnTorqueOnResetsToBoundsTheFall) {
  plant::RobotDescription robot = plant::load_robot("cool3");
  robot.servos[1].zero_ticks = 3500;
  const double turn_end = robot.servos[1].rad_of(4095.0);
  ASSERT_NEAR(turn_end, 0.913, 0.001);
  const std::atomic<bool> stop{false};
  LockstepBench bench(robot);
  const RecordSummary r = run_record(robot, torque_off_options({{1.0, 1.25}}), stop, &bench.line);
  std::printf("[ info ] %s; %s\n", r.stop_message.c_str(), r.shutdown.c_str());
  EXPECT_EQ(r.stop_reason, StopReason::kJointLimit);
  EXPECT_NE(r.stop_message.find("joint shoulder fell to"), std::string::npos) << r.stop_message;
  EXPECT_NE(r.stop_message.find("..0.913 rad (its limits within its servo's range)"),
            std::string::npos)
      << r.stop_message;
  EXPECT_NE(r.shutdown.find("holding"), std::string::npos) << r.shutdown;
  // Caught inside the interval (1.0 to 1.25 s), not at its end as before the catch watched the
  // turn; the log ends at the row before the catch.
  std::printf("[ info ] the log ends at %.3f s\n", r.log.time_s.back());
  EXPECT_GT(r.log.time_s.back(), 1.0);
  EXPECT_LT(r.log.time_s.back(), 1.245);
  double highest = -10.0;
  for (const double q : r.log.joints[1].position_rad) highest = std::max(highest, q);
  EXPECT_LT(highest, turn_end);
  bench.bus.advance_to(bench.bus.time_s() + 0.5);
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(bench.bus.plant().torque_enabled(j)) << j;
  // Held near where it was caught, not a turn away (6.28 rad).
  EXPECT_NEAR(bench.bus.plant().measurement().position_rad[1], highest, 0.5);
}

// A switching sample carries one acknowledged Write of Torque Enable per servo switched (13
// bytes out, 11 back, and the servo's Return Delay Time): at 1 Mbps with the factory's 500 µs
// that is 0.74 ms a servo, which a 4 ms sample whose reads and writes take 2.65 ms holds for
// one servo but not for three. The recording says so, and runs.
TEST(RecordTorqueOff, SaysWhenASwitchDoesNotFitItsSample) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::atomic<bool> stop{false};
  const auto warnings_of = [&](int return_delay_us, std::vector<plant::TorqueOffInterval> off) {
    dxl::VirtualBusOptions vo;
    vo.return_delay_us = return_delay_us;
    LockstepBench bench(robot, vo);
    RecorderOptions o = torque_off_options(std::move(off));
    o.sample_period_s = 0.004;
    o.duration_s = 2.0;
    const RecordSummary r = run_record(robot, o, stop, &bench.line);
    EXPECT_EQ(r.stop_reason, StopReason::kCompleted) << r.stop_message;
    std::string all;
    for (const std::string& w : r.warnings) all += w + "\n";
    return all;
  };
  const std::string three = warnings_of(500, {{1.0, 1.2}});
  std::printf("[ info ] %s", three.c_str());
  EXPECT_NE(three.find("the torque switches at 1:1.2 s write Torque Enable to 3 servos"),
            std::string::npos)
      << three;
  EXPECT_NE(three.find("about 2.22 ms more on the bus (4.87 ms"), std::string::npos) << three;
  EXPECT_EQ(warnings_of(500, {{1.0, 1.2, {"base_yaw"}}}).find("torque switch"), std::string::npos);
  EXPECT_EQ(warnings_of(0, {{1.0, 1.2}}).find("torque switch"), std::string::npos);
  // Two such intervals: one warning, for both.
  const std::string two = warnings_of(500, {{1.0, 1.2}, {1.5, 1.7, {"base_yaw"}}, {1.3, 1.4}});
  EXPECT_EQ(two.find("the torque switches"), two.rfind("the torque switches")) << two;
  EXPECT_NE(two.find("at 1:1.2 s write Torque Enable to 3 servos"), std::string::npos) << two;
  EXPECT_NE(two.find("(and those of 1 more interval)"), std::string::npos) << two;
}

// The intervals are checked before the port is opened.
TEST(RecordTorqueOff, RefusesIntervalsItCannotRunBeforeTheBus) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::atomic<bool> stop{false};
  for (const auto& [off, says] :
       std::vector<std::pair<std::vector<plant::TorqueOffInterval>, std::string>>{
           {{{1.0, 1.002}}, "END - START >= the sample period"},
           {{{1.0, 2.0, {"wrist"}}}, "1:2 s (wrist): no joint 'wrist' (the arm has base_yaw"},
           {{{3.0, 4.5}}, "ends after the excitation (4 s)"},
           {{{-1.0, 0.5}}, "expected 0 <= START"}}) {
    RecorderOptions o = torque_off_options(off);
    o.port = "/dev/no-such-port";
    try {
      run_record(robot, o, stop);
      ADD_FAILURE() << says << ": accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), "--torque-off") << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  }
}

// The base coasts 0.6 s off its goal, then its servo takes it back: with the excitation's goal
// at once, from wherever the base coasted to; with `--torque-on-blend 0.3` the goals written
// start where each joint is read and reach the excitation's 0.3 s later, the
// log saying what was written. Measured: 0.251 rad off, |duty| up to 1.0 at once, 0.31 blended.
// Where it does not help: the next test.
TEST(RecordTorqueOff, TheTorqueOnBlendTakesACoastingJointBackWithoutAJolt) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::vector<plant::TorqueOffInterval> off = {{1.6, 2.2, {"base_yaw"}}};
  const std::atomic<bool> stop{false};
  LockstepBench snap_bench(robot);
  const plant::ServoLog snap =
      run_record(robot, torque_off_options(off), stop, &snap_bench.line).log;
  RecorderOptions o = torque_off_options(off);
  o.torque_on_blend_s = 0.3;
  LockstepBench blend_bench(robot);
  const RecordSummary r = run_record(robot, o, stop, &blend_bench.line);
  ASSERT_EQ(r.stop_reason, StopReason::kCompleted) << r.stop_message;
  const plant::ServoLog& blend = r.log;
  ASSERT_EQ(blend.size(), snap.size());
  EXPECT_EQ(blend.metadata.at("torque_on_blend_s"), "0.3");
  const size_t on = 440, end = 500;  // 2.2 s: torque on again; 2.5 s: the blend's end
  const plant::JointChannels &b = blend.joints[0], &s = snap.joints[0];
  ASSERT_EQ(b.torque_enable[on - 1], 0.0);
  ASSERT_EQ(b.torque_enable[on], 1.0);
  EXPECT_EQ(b.goal_rad[on], b.position_rad[on]);
  for (size_t k = 0; k < on; ++k) ASSERT_EQ(b.goal_rad[k], s.goal_rad[k]) << k;
  for (size_t k = end; k < blend.size(); ++k) ASSERT_EQ(b.goal_rad[k], s.goal_rad[k]) << k;
  for (size_t j = 1; j < 3; ++j)  // the joints that kept their torque: their goals as they were
    for (size_t k = 0; k < blend.size(); ++k)
      ASSERT_EQ(blend.joints[j].goal_rad[k], snap.joints[j].goal_rad[k]) << j << " " << k;
  double peak_snap = 0.0, peak_blend = 0.0;
  for (size_t k = on; k < end; ++k) {
    peak_snap = std::max(peak_snap, std::abs(s.duty[k]));
    peak_blend = std::max(peak_blend, std::abs(b.duty[k]));
  }
  std::printf(
      "[ info ] the base %.3f rad off its goal as its torque comes on: |duty| up to %.3f at "
      "once, %.3f blended\n",
      s.goal_rad[on] - s.position_rad[on], peak_snap, peak_blend);
  EXPECT_LT(peak_blend, 0.5 * peak_snap);
  o.torque_on_blend_s = -0.1;
  o.port = "/dev/no-such-port";
  try {
    run_record(robot, o, stop);
    ADD_FAILURE() << "a negative blend accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "--torque-on-blend") << e.what();
  }
}

// The measurements docs/deploy.md quotes for `--torque-on-blend 0.3`, beside the test above:
// the base coasting 0.6 s from 2.0 s (0.45 rad off its goal as its torque comes on: |duty| up to
// 1.0 at once, 0.59 blended) and from 2.8 s (0.035 rad off a goal that moves on: 0.27 at once,
// 0.37 blended, as the blend catches up), and the whole arm after a 0.2 s fall (of the three
// joints' 180 samples in the 0.3 s after it, 59 at full PWM at once, 50 blended: the servos must
// stop the fall and lift the arm).
TEST(RecordTorqueOff, TheTorqueOnBlendHelpsWhereTheJointIsFarFromItsGoal) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const std::atomic<bool> stop{false};
  const double limit = robot.servos[1].servo.firmware.duty_max();
  struct Back {
    double gap_rad = 0.0, peak_at_once = 0.0, peak_blended = 0.0;
    int full_at_once = 0, full_blended = 0;  // samples at full PWM, summed over the joints
  };
  // The 0.3 s after `off` ends, recorded with the goals at once and blended.
  const auto back = [&](const plant::TorqueOffInterval& off) {
    std::vector<plant::ServoLog> logs;
    for (const double blend : {0.0, 0.3}) {
      RecorderOptions o = torque_off_options({off});
      o.torque_on_blend_s = blend;
      LockstepBench bench(robot);
      const RecordSummary r = run_record(robot, o, stop, &bench.line);
      EXPECT_EQ(r.stop_reason, StopReason::kCompleted) << r.stop_message;
      logs.push_back(r.log);
    }
    const auto on = static_cast<size_t>(std::lround(off.end_s / 0.005));
    Back b;
    b.gap_rad = logs[0].joints[0].goal_rad[on] - logs[0].joints[0].position_rad[on];
    for (size_t j = 0; j < 3; ++j) {
      for (size_t k = on; k < on + 60; ++k) {
        const double once = std::abs(logs[0].joints[j].duty[k]);
        const double blended = std::abs(logs[1].joints[j].duty[k]);
        if (j == 0) b.peak_at_once = std::max(b.peak_at_once, once);
        if (j == 0) b.peak_blended = std::max(b.peak_blended, blended);
        b.full_at_once += once >= limit;
        b.full_blended += blended >= limit;
      }
    }
    std::printf(
        "[ info ] torque on at %.1f s: the base %.3f rad off, |duty| up to %.3f at once, %.3f "
        "blended; %d and %d of the joints' samples at full PWM\n",
        off.end_s, b.gap_rad, b.peak_at_once, b.peak_blended, b.full_at_once, b.full_blended);
    return b;
  };
  const Back far = back({2.0, 2.6, {"base_yaw"}});
  EXPECT_GT(std::abs(far.gap_rad), 0.3);
  EXPECT_EQ(far.peak_at_once, limit);
  EXPECT_LT(far.peak_blended, 0.7 * limit);
  const Back near = back({2.8, 3.4, {"base_yaw"}});
  EXPECT_LT(std::abs(near.gap_rad), 0.05);
  EXPECT_GT(near.peak_blended, near.peak_at_once);  // no help: the blend catches up
  const Back fall = back({2.0, 2.2});
  EXPECT_GT(fall.full_blended, 40);  // still many samples at full PWM
  EXPECT_LT(fall.full_blended, fall.full_at_once);
}

}  // namespace
}  // namespace smc::deploy
