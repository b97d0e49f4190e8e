// Fault injection in the closed loop: NaN and Inf readings, spikes, a frozen sensor, missed
// cycles, latency bursts and a servo that disappears. Whatever the fault, every goal sent is
// finite and within the joint limits; short faults are ridden through (the guard replaces the
// readings), lasting ones stop the run holding the last good position (docs/control.md,
// "Faults").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>

#include "smc/control/closed_loop.h"
#include "smc/control/gains_file.h"
#include "smc/control/measurement_guard.h"

namespace smc::control {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

struct FaultRun {
  ClosedLoopResult result;
  double worst_limit_violation_rad = 0.0;  // > 0: a goal outside [lower, upper]
  bool all_finite = true;
};

FaultRun run_faulty(const std::string& controller,
                    const decltype(ClosedLoopOptions::inject)& inject, double duration_s = 4.0) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const plant::PlantModel model(robot);
  GainSet gains;
  if (controller == "abnftsmc") {
    gains =
        load_gain_file(std::string(SMC_SOURCE_DIR) + "/tune/gains/cool3-abnftsmc.gains.yaml").gains;
  }
  auto c = make_controller(controller, robot, gains, 0.002);
  const ConverterParams conv = make_converter(robot, ConverterKind::kDynamic, 0.003);
  const auto traj = plant::make_multisine(
      {robot.home_rad, std::vector<double>(3, 0.4), {0.25, 0.6, 1.3}, duration_s, 0.5});
  ClosedLoopOptions o;
  o.inject = inject;
  FaultRun r;
  r.result = run_closed_loop(model, *c, conv, *traj, o);
  for (const auto& rec : r.result.records) {
    r.all_finite = r.all_finite && rec.goal_rad.allFinite() && rec.torque_desired_nm.allFinite();
    for (int j = 0; j < 3; ++j) {
      const auto& jt = robot.arm.joints[j];
      r.worst_limit_violation_rad =
          std::max({r.worst_limit_violation_rad, jt.lower_rad - rec.goal_rad[j],
                    rec.goal_rad[j] - jt.upper_rad});
    }
  }
  return r;
}

void print(const char* what, const FaultRun& r) {
  std::printf("[ info ] %-34s RMS %7.2f mrad, %ld replaced, %ld missed, %s\n", what,
              1e3 * r.result.metrics.rms_error_rad, r.result.replaced_readings,
              r.result.missed_cycles,
              r.result.fault.empty() ? "ran to the end" : r.result.fault.c_str());
}

double baseline_rms() {
  static const double rms = run_faulty("abnftsmc", {}).result.metrics.rms_error_rad;
  return rms;
}

// A window [t0, t1) of trajectory time.
auto during(double t0, double t1) {
  return [t0, t1](double t) { return t >= t0 && t < t1; };
}

TEST(FaultInjection, NonFiniteReadingsForAFewCyclesAreRiddenThrough) {
  const auto window = during(1.0, 1.0 + 3 * 0.002);
  const FaultRun nan = run_faulty("abnftsmc", [&](double t, JointVectord& q, JointVectord&) {
    if (window(t)) q[1] = kNaN;
    return true;
  });
  const FaultRun inf = run_faulty("abnftsmc", [&](double t, JointVectord&, JointVectord& qd) {
    if (window(t)) qd[2] = -kInf;
    return true;
  });
  print("NaN position, 3 cycles", nan);
  print("-Inf velocity, 3 cycles", inf);
  for (const FaultRun* r : {&nan, &inf}) {
    EXPECT_TRUE(r->result.fault.empty()) << r->result.fault;
    EXPECT_EQ(r->result.replaced_readings, 3);
    EXPECT_TRUE(r->all_finite);
    EXPECT_LE(r->worst_limit_violation_rad, 0.0);
    EXPECT_LT(r->result.metrics.rms_error_rad, 1.2 * baseline_rms());
  }
}

TEST(FaultInjection, AServoThatDisappearsStopsTheRunHoldingItsLastPosition) {
  // From t = 1 s the shoulder's servo reports nothing usable (NaN), for good.
  const FaultRun r = run_faulty("abnftsmc", [](double t, JointVectord& q, JointVectord& qd) {
    if (t >= 1.0) q[1] = qd[1] = kNaN;
    return true;
  });
  print("shoulder gone at 1 s", r);
  EXPECT_EQ(r.result.fault, "joint shoulder: 5 readings in a row rejected (last: not finite)");
  ASSERT_FALSE(r.result.records.empty());
  const ClosedLoopRecord& last = r.result.records.back();
  EXPECT_NEAR(last.time_s, 1.0 + 4 * 0.002, 1e-9);  // the fifth bad reading
  EXPECT_TRUE(r.all_finite);
  EXPECT_LE(r.worst_limit_violation_rad, 0.0);
  // The hold goal is where the arm is (the prediction of 5 cycles), not a jump.
  EXPECT_LT((last.goal_rad - last.position_rad).cwiseAbs().maxCoeff(), 0.05);
}

TEST(FaultInjection, SpikesAreReplacedByThePrediction) {
  const FaultRun r = run_faulty("abnftsmc", [](double t, JointVectord& q, JointVectord& qd) {
    if (std::abs(t - 1.5) < 1e-9) q[0] += 1.0;    // one reading 1 rad off
    if (std::abs(t - 2.5) < 1e-9) qd[2] = 500.0;  // and a velocity no servo reaches
    return true;
  });
  print("spikes", r);
  EXPECT_TRUE(r.result.fault.empty()) << r.result.fault;
  EXPECT_EQ(r.result.replaced_readings, 2);
  EXPECT_TRUE(r.all_finite);
  EXPECT_LE(r.worst_limit_violation_rad, 0.0);
  EXPECT_LT(r.result.metrics.rms_error_rad, 1.2 * baseline_rms());
}

TEST(FaultInjection, AFrozenSensorIsAFault) {
  // From t = 1 s the base's reading stays what it was, with zero velocity.
  double frozen = kNaN;
  const FaultRun r = run_faulty("abnftsmc", [&](double t, JointVectord& q, JointVectord& qd) {
    if (t >= 1.0) {
      if (std::isnan(frozen)) frozen = q[0];
      q[0] = frozen;
      qd[0] = 0.0;
    }
    return true;
  });
  print("base reading frozen at 1 s", r);
  EXPECT_NE(r.result.fault.find("joint base_yaw: reading unchanged for"), std::string::npos)
      << r.result.fault;
  ASSERT_FALSE(r.result.records.empty());
  EXPECT_GE(r.result.records.back().time_s, 1.3);
  EXPECT_LT(r.result.records.back().time_s, 2.5);
  EXPECT_TRUE(r.all_finite);
  EXPECT_LE(r.worst_limit_violation_rad, 0.0);
}

TEST(FaultInjection, MissedCyclesAreRiddenThrough) {
  // Three periods in a row missed every 0.5 s (the loop stalled; the servos keep their goal).
  const FaultRun r = run_faulty("abnftsmc", [](double t, JointVectord&, JointVectord&) {
    const double phase = std::fmod(t + 1.0, 0.5);
    return !(t > 0.0 && phase < 3 * 0.002 - 1e-9);
  });
  print("3 missed cycles every 0.5 s", r);
  EXPECT_TRUE(r.result.fault.empty()) << r.result.fault;
  EXPECT_GE(r.result.missed_cycles, 20);
  EXPECT_TRUE(r.all_finite);
  EXPECT_LE(r.worst_limit_violation_rad, 0.0);
  EXPECT_FALSE(r.result.metrics.diverged);
  EXPECT_LT(r.result.metrics.rms_error_rad, 2.0 * baseline_rms());
}

// RMS error over records with time in [t0, t1).
double window_rms(const ClosedLoopResult& r, double t0, double t1) {
  double sq = 0.0;
  long count = 0;
  for (const auto& rec : r.records) {
    if (rec.time_s < t0 || rec.time_s >= t1) continue;
    sq += (rec.position_rad - rec.reference_rad).squaredNorm();
    count += rec.position_rad.size();
  }
  return count ? std::sqrt(sq / static_cast<double>(count)) : 0.0;
}

TEST(FaultInjection, ALatencyBurstIsRiddenThroughAndTrackingRecovers) {
  // From 1.0 to 1.3 s the readings arrive 20 ms late (10 periods more than usual): the loop
  // loses tracking during the burst (documented), stays bounded, and recovers after it.
  std::deque<std::pair<JointVectord, JointVectord>> history;
  const FaultRun r = run_faulty("abnftsmc", [&](double t, JointVectord& q, JointVectord& qd) {
    history.emplace_back(q, qd);
    if (history.size() > 11) history.pop_front();
    if (t >= 1.0 && t < 1.3) {
      q = history.front().first;
      qd = history.front().second;
    }
    return true;
  });
  const FaultRun clean = run_faulty("abnftsmc", {});
  const double during = window_rms(r.result, 1.0, 1.5), after = window_rms(r.result, 2.0, 4.0);
  const double clean_after = window_rms(clean.result, 2.0, 4.0);
  print("20 ms latency burst, 0.3 s", r);
  std::printf(
      "[ info ]   RMS 1.0-1.5 s %.2f mrad, 2-4 s %.2f mrad (no burst: %.2f mrad), max %.1f "
      "mrad\n",
      1e3 * during, 1e3 * after, 1e3 * clean_after, 1e3 * r.result.metrics.max_error_rad);
  EXPECT_TRUE(r.result.fault.empty()) << r.result.fault;
  EXPECT_TRUE(r.all_finite);
  EXPECT_LE(r.worst_limit_violation_rad, 0.0);
  EXPECT_FALSE(r.result.metrics.diverged);
  EXPECT_LT(r.result.metrics.max_error_rad, 0.25);
  EXPECT_LT(after, 1.5 * clean_after);
}

TEST(FaultInjection, EveryControllerKeepsItsGoalsFiniteAndWithinLimits) {
  for (const std::string& name : controller_names()) {
    const FaultRun nan = run_faulty(
        name,
        [](double t, JointVectord& q, JointVectord& qd) {
          if (t >= 0.5 && t < 0.506) q.setConstant(kNaN);  // every joint, 3 cycles
          if (std::abs(t - 1.0) < 1e-9) qd.setConstant(kInf);
          if (t >= 1.5) q[2] = qd[2] = kNaN;  // then the elbow disappears
          return true;
        },
        2.0);
    print(name.c_str(), nan);
    EXPECT_TRUE(nan.all_finite) << name;
    EXPECT_LE(nan.worst_limit_violation_rad, 0.0) << name;
    EXPECT_EQ(nan.result.fault, "joint elbow: 5 readings in a row rejected (last: not finite)")
        << name;
  }
}

// After readings were replaced the prediction ages: a real reading that comes back 0.3 rad
// from it (the joint braked while nothing was read) is accepted, not taken for a spike.
TEST(MeasurementGuardTest, AcceptsTheReadingThatComesBackAfterABlackout) {
  MeasurementGuard g({"a"}, 0.002);
  JointVectord q(1), qd(1), ref = JointVectord::Zero(1);
  q << 0.0;
  qd << 40.0 / 3.0;  // 13.3 rad/s
  g.reset(q, qd);
  for (int k = 0; k < 4; ++k) {
    q[0] = qd[0] = kNaN;
    EXPECT_EQ(g.check(q, qd, ref), MeasurementGuard::Verdict::kRepaired);
  }
  EXPECT_NEAR(q[0], 5 * 0.002 * 40.0 / 3.0 - 0.002 * 40.0 / 3.0, 1e-12);  // held velocity
  q[0] -= 0.3;
  qd[0] = 0.0;
  const double came_back = q[0];
  EXPECT_EQ(g.check(q, qd, ref), MeasurementGuard::Verdict::kOk);
  EXPECT_EQ(q[0], came_back);
  // A fresh spike right after is still one.
  q[0] += 0.3;
  EXPECT_EQ(g.check(q, qd, ref), MeasurementGuard::Verdict::kRepaired);
  EXPECT_EQ(g.replaced_readings(), 5);
}

TEST(MeasurementGuardTest, RefusesBadOptions) {
  GuardOptions o;
  o.max_bad_cycles = 0;
  EXPECT_THROW(MeasurementGuard({"a"}, 0.002, o), std::invalid_argument);
  o = {};
  o.spike_rad = kNaN;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_THROW(MeasurementGuard({"a"}, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace smc::control
