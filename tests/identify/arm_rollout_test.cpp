// The whole-arm rollout (identify/src/arm_rollout.h) against known truth: the Bullet plant,
// which integrates the same servo and arm model more finely (Heun, coupled dry friction), run
// with the robot file's values; and its Jet derivatives against central differences.
#include "arm_rollout.h"  // identify/src: detail::rollout_arm

#include <ceres/ceres.h>
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numbers>
#include <numeric>
#include <string>

#include "arm_cost.h"  // identify/src: detail::ArmCost
#include "smc/plant/plant.h"
#include "smc/plant/recorder.h"
#include "smc/plant/trajectory.h"

namespace smc::identify::detail {
namespace {

struct Truth {
  plant::RobotDescription robot;
  ArmRolloutSetup setup;
  ArmFitLog log;
  std::vector<std::vector<double>> servo;  // the robot file's values, per joint
  std::vector<double> payload;
};

// A multi-sine of every joint of `robot` on the plant (no latency, no noise: the rollout's read
// delay is then 0), and the parameters it was made with. `exact`: the plant's semi-implicit
// Euler integrator (the rollout's) and no whole ticks.
// `fine`: the plant's Heun integrator at ten steps per firmware tick and no whole ticks (close to
// the continuous-time arm).
// `fine_ticks` with `fine`: the finely integrated plant in whole ticks (as a servo).
// `encoder_offset`: the plant's PlantOptions::encoder_offset_rad (a calibration error).
Truth make_truth(double duration_s, bool exact = false, bool torque_off = false, bool fine = false,
                 const std::string& robot = "cool3", bool fine_ticks = false,
                 std::vector<plant::TorqueOffInterval> intervals = {},
                 std::vector<double> encoder_offset = {}) {
  Truth t;
  t.robot = plant::load_robot(robot);
  plant::PlantOptions po;
  po.bus_latency_s = 0.0;
  po.encoder_offset_rad = std::move(encoder_offset);
  if (exact) {
    po.quantize = false;
    po.integrator = plant::Integrator::kSemiImplicitEuler;
  }
  if (fine) {
    po.quantize = fine_ticks;
    po.substeps_per_tick = 10;
  }
  const plant::PlantModel model(t.robot, po);
  plant::ExcitationSpec spec;
  spec.center_rad = t.robot.home_rad;
  spec.amplitude_rad = plant::excitation_amplitudes(t.robot.arm, 0.4, {});
  spec.frequencies_hz = {0.3, 0.7, 1.1};
  spec.duration_s = duration_s;
  plant::OpenLoopOptions oo;
  // Torque off for 0.15 s (the arm falls, friction alone brakes it): where the back-EMF and the
  // viscous friction part.
  if (torque_off) oo.torque_off = {{3.0, 3.15}};
  if (!intervals.empty()) oo.torque_off = std::move(intervals);
  const plant::ServoLog rec = plant::record_open_loop(model, *plant::make_excitation(spec), oo);
  t.log = arm_fit_log_of_recording(rec, t.robot, 0.005);
  for (const plant::JointServo& js : t.robot.servos)
    t.servo.push_back(arm_servo_parameters(js.servo));
  for (const plant::JointServo& js : t.robot.servos) t.setup.servos.push_back(js.servo);
  t.setup.arm = t.robot.arm;
  t.setup.quantize = !exact && (!fine || fine_ticks);
  // The plant's firmware, tick for tick.
  t.setup.encoder = t.setup.quantize ? ArmRolloutSetup::Encoder::kWholeTicks
                                     : ArmRolloutSetup::Encoder::kContinuous;
  if (exact) t.setup.integrator = ArmRolloutSetup::Integrator::kSemiImplicitEuler;
  for (plant::ArmJoint& j : t.setup.arm.joints) j.armature_kg_m2 = 0.0;
  EXPECT_TRUE(t.robot.payload.has_value());
  t.setup.payload_joint = t.robot.payload->joint_index;
  t.setup.payload_inertia_kg_m2 = t.robot.payload->inertia.inertia_kg_m2;
  const Eigen::Vector3d c = t.robot.payload->inertia.com_m;
  t.payload = {t.robot.payload->inertia.mass_kg, c.x(), c.y(), c.z()};
  return t;
}

// `reading_noise_rad`: rollout_arm's (0: continuous readings); `offset`: its encoder offsets
// (empty: none).
std::vector<double> rollout(const Truth& t, const std::vector<std::vector<double>>& servo,
                            const std::vector<double>& payload, double reading_noise_rad = 0.0,
                            const std::vector<double>& offset = {}) {
  const int n = t.setup.arm.dof();
  std::vector<const double*> blocks;
  for (const auto& s : servo) blocks.push_back(s.data());
  std::vector<double> q0(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) q0[static_cast<size_t>(j)] = t.log.position(j, 0);
  std::vector<double> out(static_cast<size_t>(n * t.log.samples));
  rollout_arm<double>(t.setup, t.log, blocks, payload.data(), 0.0, q0.data(), out.data(),
                      &reading_noise_rad, offset.empty() ? nullptr : offset.data());
  return out;
}

double rms_error(const Truth& t, const std::vector<double>& q, int joint) {
  double sum = 0.0;
  for (int k = 0; k < t.log.samples; ++k) {
    const double e = q[static_cast<size_t>(joint * t.log.samples + k)] - t.log.position(joint, k);
    sum += e * e;
  }
  return std::sqrt(sum / t.log.samples);
}

// With the true parameters the free rollout follows the plant it models over a 6 s log: what
// is left is the integrator (the rollout's trapezoid against the plant's Heun) and the rounding
// to whole ticks that then differs (measured: 0.44 / 0.45 / 0.44 mrad RMS). A wrong payload
// (0.1 kg instead of 0.2) is far further off (measured: 4.1 / 21.3 / 11.7 mrad), so the rollout
// sees what the fit must identify.
TEST(ArmRollout, ReproducesThePlantWithTheTrueParameters) {
  const Truth t = make_truth(6.0);
  const std::vector<double> q = rollout(t, t.servo, t.payload);
  std::vector<double> light = t.payload;
  light[kPayloadMass] *= 0.5;
  const std::vector<double> q_light = rollout(t, t.servo, light);
  for (int j = 0; j < t.setup.arm.dof(); ++j) {
    const double e = rms_error(t, q, j), e_light = rms_error(t, q_light, j);
    std::printf("[ info ] %s: RMS %.3f mrad with the truth, %.3f mrad with half the payload\n",
                t.robot.arm.joints[static_cast<size_t>(j)].name.c_str(), 1e3 * e, 1e3 * e_light);
    EXPECT_LT(e, 1e-3) << "joint " << j;
  }
  EXPECT_GT(rms_error(t, q_light, 1), 10.0 * rms_error(t, q, 1));  // the shoulder lifts it
}

// An arm whose encoders are off its kinematics (the plant's encoder_offset_rad: the shoulder
// 20 mrad ahead, the elbow 14 mrad behind; the base's too, though nothing depends on its angle):
// with the plant's Euler integrator and no rounding, the rollout given the same offsets follows
// it as closely as the calibrated arm's (measured: below 0.05 µrad), and without them it does
// not (measured: 2.37 and 0.72 mrad RMS on the shoulder and the elbow, 0.40 on the base through
// the coupling: the gravity torques taken at the wrong angles).
TEST(ArmRollout, TakesTheDynamicsAtTheReadingsLessTheEncoderOffsets) {
  const std::vector<double> offset = {0.01, 0.02, -0.014};
  const Truth t = make_truth(6.0, true, true, false, "cool3", false, {}, offset);
  const std::vector<double> with = rollout(t, t.servo, t.payload, 0.0, offset);
  const std::vector<double> without = rollout(t, t.servo, t.payload);
  for (int j = 0; j < t.setup.arm.dof(); ++j) {
    std::printf("[ info ] %s: RMS %.4f mrad with the offsets, %.4f mrad without\n",
                t.robot.arm.joints[static_cast<size_t>(j)].name.c_str(),
                1e3 * rms_error(t, with, j), 1e3 * rms_error(t, without, j));
    EXPECT_LT(rms_error(t, with, j), 2e-5) << "joint " << j;
  }
  // The log starts where the encoders read the first goal: the rollout's first sample too.
  for (int j = 0; j < t.setup.arm.dof(); ++j)
    EXPECT_NEAR(t.log.position(j, 0), t.log.goal(j, 0), 1e-12) << "joint " << j;
  EXPECT_GT(rms_error(t, without, 1), 50.0 * rms_error(t, with, 1));
  EXPECT_GT(rms_error(t, without, 2), 50.0 * rms_error(t, with, 2));
}

// With the plant's own Euler integrator and no rounding the two compute the same model, through
// a torque-off interval too (the arm falls 0.15 s, friction alone acting: where back-EMF and
// viscous friction part): what is left is the plant's inverse mass matrix, refreshed every
// 0.01 rad of motion instead of every step (measured: a few µrad). With the plant's default
// Heun integrator, that fall costs the Euler rollout 1.96 mrad RMS on the shoulder (0.64
// without it): the integrator is the rollout's known approximation.
TEST(ArmRollout, MatchesThePlantsEulerIntegratorWithoutRounding) {
  const Truth t = make_truth(6.0, true, true);
  const std::vector<double> q = rollout(t, t.servo, t.payload);
  for (int j = 0; j < t.setup.arm.dof(); ++j) EXPECT_LT(rms_error(t, q, j), 2e-5) << "joint " << j;
  // The same with one joint's torque off at a time: the base coasting 0.5 s while the arm
  // follows its goals, then the elbow falling alone (measured: 0.007 / 0.002 / 0.003 mrad).
  const Truth one = make_truth(6.0, true, false, false, "cool3", false,
                               {{3.0, 3.5, {"base_yaw"}}, {4.5, 4.8, {"elbow"}}});
  ASSERT_EQ(one.log.torque_on[0 * one.log.samples + 650], 0.0);  // 3.25 s: the base off
  ASSERT_EQ(one.log.torque_on[1 * one.log.samples + 650], 1.0);
  const std::vector<double> q_one = rollout(one, one.servo, one.payload);
  for (int j = 0; j < one.setup.arm.dof(); ++j)
    EXPECT_LT(rms_error(one, q_one, j), 2e-5) << "joint " << j << ", one joint's torque off";
}

// The same on arm6 (six joints, the wrist's axes turned by the URDF's origins): the rollout's
// rigid-body model is the plant's (measured: 0.031 / 0.031 / 0.011 / 0.007 / 0.009 / 0.006 mrad
// RMS, the plant's stale inverse mass again), while 3% more armature on the yaw joint, the
// error the arm6 validation of docs/identify.md shows, moves it far more (measured: 0.145 mrad
// on j1_yaw, 4.7 times the match).
TEST(ArmRollout, MatchesThePlantsEulerIntegratorWithoutRoundingOnSixJoints) {
  const Truth t = make_truth(6.0, true, true, false, "arm6");
  const std::vector<double> q = rollout(t, t.servo, t.payload);
  std::vector<std::vector<double>> heavier = t.servo;
  heavier[0][kArmArmature] *= 1.03;
  const std::vector<double> q_heavier = rollout(t, heavier, t.payload);
  for (int j = 0; j < t.setup.arm.dof(); ++j) {
    std::printf("[ info ] %s: RMS %.4f mrad\n",
                t.robot.arm.joints[static_cast<size_t>(j)].name.c_str(), 1e3 * rms_error(t, q, j));
    EXPECT_LT(rms_error(t, q, j), 5e-5) << "joint " << j;
  }
  std::printf("[ info ] j1_yaw with 3%% more armature: RMS %.4f mrad\n",
              1e3 * rms_error(t, q_heavier, 0));
  EXPECT_GT(rms_error(t, q_heavier, 0), 3.0 * rms_error(t, q, 0));
}

// Against the continuous-time arm (the plant at ten Heun steps per firmware tick, no rounding
// on either side), over a log with torque off: the rollout's trapezoid in the velocity-
// proportional torques against the semi-implicit Euler step it replaced, both at one step per
// tick. The Euler step's damping error is what biased the whole-arm fit (docs/identify.md).
// Each joint's trapezoid within `bound` [rad RMS] and within half the Euler step's error.
void expect_trapezoid_follows_the_fine_plant(const std::string& robot, double bound) {
  const Truth t = make_truth(6.0, false, true, true, robot);
  Truth euler = t;
  euler.setup.integrator = ArmRolloutSetup::Integrator::kSemiImplicitEuler;
  const std::vector<double> q = rollout(t, t.servo, t.payload);
  const std::vector<double> qe = rollout(euler, t.servo, t.payload);
  for (int j = 0; j < t.setup.arm.dof(); ++j) {
    const double e = rms_error(t, q, j), ee = rms_error(t, qe, j);
    std::printf("[ info ] %s: RMS %.4f mrad trapezoid, %.4f mrad semi-implicit Euler\n",
                t.robot.arm.joints[static_cast<size_t>(j)].name.c_str(), 1e3 * e, 1e3 * ee);
    EXPECT_LT(e, bound) << "joint " << j;
    EXPECT_LT(e, 0.5 * ee) << "joint " << j;
  }
}

// Measured: 0.0016 / 0.0051 / 0.0044 mrad against Euler's 0.316 / 1.870 / 0.701 (0.025 / 0.034 /
// 0.017 before the reversals were integrated finer and the plant's friction solve kept its
// inverse mass fresh; with M, h and the dry friction at the tick's start, 0.068 / 0.096 / 0.159).
TEST(ArmRollout, TrapezoidFollowsAFinelyIntegratedPlant) {
  expect_trapezoid_follows_the_fine_plant("cool3", 0.012e-3);
}

// The same on arm6 (measured: 0.0037 / 0.027 / 0.0068 / 0.011 / 0.013 / 0.021 mrad trapezoid,
// 0.44 / 3.28 / 1.07 / 0.29 / 0.72 / 0.31 mrad Euler; 0.038 / 0.061 / 0.047 / 0.014 / 0.038 /
// 0.020 before, as above; at the tick's start the trapezoid left 0.115 / 0.185 / 0.249 / 0.058 /
// 0.065 / 0.042).
TEST(ArmRollout, TrapezoidFollowsAFinelyIntegratedPlantOnSixJoints) {
  expect_trapezoid_follows_the_fine_plant("arm6", 0.05e-3);
}

// A joint whose torque is off integrates whatever its rollout gets wrong, and nothing corrects
// it: arm6's yaw coasting 0.4 s three times beside the other joints' multi-sine, against the
// plant at ten Heun steps per tick (no rounding). One step per tick applied the friction of the
// tick's end to all of a tick in which the yaw's velocity reversed, 0.15 s before the second
// coast, and the yaw then drifted off by up to 0.18 mrad; ticks like it integrated again in
// eight steps (ArmRolloutSetup::crossing_steps_per_tick) leave at most `bound` [rad] (measured:
// 0.0085 / 0.0065 / 0.0060 mrad against 0.036 / 0.183 / 0.176 mrad in one step).
TEST(ArmRollout, ACoastingJointFollowsTheFinePlantThroughItsVelocityReversals) {
  const std::vector<double> starts = {3.0, 7.0, 11.0};
  std::vector<plant::TorqueOffInterval> coasts;
  for (double s : starts) coasts.push_back({s, s + 0.4, {"j1_yaw"}});
  Truth t = make_truth(14.0, false, false, true, "arm6", false, coasts);
  auto worst = [&](int crossing_steps) {
    t.setup.crossing_steps_per_tick = crossing_steps;
    const std::vector<double> q = rollout(t, t.servo, t.payload);
    std::vector<double> out;
    for (double s : starts) {
      double e = 0.0;
      for (int k = static_cast<int>(std::lround(s / t.log.period_s));
           k <= static_cast<int>(std::lround((s + 0.4) / t.log.period_s)); ++k) {
        e = std::max(e, std::abs(q[static_cast<size_t>(k)] - t.log.position(0, k)));
      }
      out.push_back(e);
    }
    return out;
  };
  const std::vector<double> fine = worst(8), one = worst(1);
  for (size_t c = 0; c < starts.size(); ++c) {
    std::printf("[ info ] coast at %.0f s: %.4f mrad (one step per tick: %.4f)\n", starts[c],
                1e3 * fine[c], 1e3 * one[c]);
    EXPECT_LT(fine[c], 0.015e-3) << "coast " << c;
  }
  EXPECT_GT(*std::max_element(one.begin(), one.end()), 0.1e-3);  // what the re-integration mends
}

// The encoder's staircase (ArmRolloutSetup::Encoder): whole and half ticks kept, flat at whole
// ticks (slope 0), twice as steep half-way, monotone; against the finely integrated plant in
// whole ticks, with the goals in whole ticks, it follows closer than the continuous encoder:
// rounded as the encoder rounds, it reads the plant's tick in 98.4 / 95.2 / 96.8 / 97.8 / 97.1
// / 98.1% of the samples on arm6, the continuous encoder in 97.9 / 94.2 / 96.1 / 96.8 / 96.3 /
// 97.2% (measured; the RMS against the readings is their rounding's, 0.44 mrad, either way).
TEST(ArmRollout, StaircaseEncoderFollowsTheQuantisedPlantCloser) {
  using Jet = ceres::Jet<double, 1>;
  for (double k : {-3.0, 0.0, 2.0, 17.0}) {
    EXPECT_NEAR(staircase_ticks(k), k, 1e-12);
    EXPECT_NEAR(staircase_ticks(k + 0.5), k + 0.5, 1e-12);
    EXPECT_NEAR(staircase_ticks(Jet(k, 0)).v[0], 0.0, 1e-12);
    EXPECT_NEAR(staircase_ticks(Jet(k + 0.5, 0)).v[0], 2.0, 1e-12);
  }
  for (double x = -2.0; x < 2.0; x += 0.01)
    EXPECT_LE(staircase_ticks(x), staircase_ticks(x + 0.01));
  const Truth t = make_truth(6.0, false, true, true, "arm6", true);
  Truth continuous = t;
  continuous.setup.encoder = ArmRolloutSetup::Encoder::kContinuous;
  Truth staircase = t;
  staircase.setup.encoder = ArmRolloutSetup::Encoder::kStaircase;
  const std::vector<double> qs = rollout(staircase, t.servo, t.payload);
  const std::vector<double> qc = rollout(continuous, t.servo, t.payload);
  // The readings are whole ticks: the share of samples where the rollout, rounded as the
  // encoder rounds, reads the plant's tick.
  const auto same_tick = [&](const std::vector<double>& q, int j) {
    const double tick = t.setup.servos[static_cast<size_t>(j)].rad_per_tick();
    int same = 0;
    for (int k = 0; k < t.log.samples; ++k) {
      same += std::lround(q[static_cast<size_t>(j * t.log.samples + k)] / tick) ==
              std::lround(t.log.position(j, k) / tick);
    }
    return static_cast<double>(same) / t.log.samples;
  };
  for (int j = 0; j < t.setup.arm.dof(); ++j) {
    const double es = same_tick(qs, j), ec = same_tick(qc, j);
    std::printf(
        "[ info ] %s: the plant's tick read in %.1f%% of samples (staircase), %.1f%% "
        "(continuous); RMS %.4f, %.4f mrad\n",
        t.robot.arm.joints[static_cast<size_t>(j)].name.c_str(), 100.0 * es, 100.0 * ec,
        1e3 * rms_error(t, qs, j), 1e3 * rms_error(t, qc, j));
    EXPECT_GT(es, ec) << "joint " << j;
  }
}

// The firmware's noisy encoder (FirmwareNoise, what `--simulated-deviations` makes its replicas
// with), against what it must be: without noise, the whole-tick firmware tick for tick and the
// position rounded as the host reads it; with the torque off (the firmware not acting, so the
// arm moves as without noise), each reading the rounded noisy position, whose error has mean 0
// and variance σ² + tick²/12 (Sheppard's correction; the rounding's error is nearly independent
// of the noise's at σ = 0.6 tick); one seed, one replica.
TEST(ArmRollout, FirmwareNoiseIsTheEncodersRoundedNoisyReading) {
  const auto noisy = [](const Truth& t, double stddev_rad, std::uint64_t seed,
                        double read_delay_s = 0.0) {
    const int n = t.setup.arm.dof();
    std::vector<const double*> blocks;
    for (const auto& s : t.servo) blocks.push_back(s.data());
    std::vector<double> q0(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) q0[static_cast<size_t>(j)] = t.log.position(j, 0);
    FirmwareNoise noise;
    noise.stddev_rad = stddev_rad;
    noise.rng.seed(seed);
    std::vector<double> out(static_cast<size_t>(n * t.log.samples));
    rollout_arm<double>(t.setup, t.log, blocks, t.payload.data(), read_delay_s, q0.data(),
                        out.data(), nullptr, nullptr, &noise);
    return out;
  };
  const Truth t = make_truth(3.0);  // whole ticks: the firmware's encoder rounded
  ASSERT_EQ(t.setup.encoder, ArmRolloutSetup::Encoder::kWholeTicks);
  const std::vector<double> q = rollout(t, t.servo, t.payload);  // continuous readings
  const std::vector<double> quiet = noisy(t, 0.0, 1);
  for (int j = 0; j < t.setup.arm.dof(); ++j) {
    const double tick = t.setup.servos[static_cast<size_t>(j)].rad_per_tick();
    for (int k = 0; k < t.log.samples; ++k) {
      const size_t i = static_cast<size_t>(j * t.log.samples + k);
      ASSERT_EQ(quiet[i], std::round(q[i] / tick) * tick) << "joint " << j << ", sample " << k;
    }
  }
  // A read delay of 1.4 firmware ticks is read at the nearest tick, as the plant's latency:
  // the readings one tick late (the continuous rollout at exactly one tick's delay, rounded).
  {
    const int n = t.setup.arm.dof();
    std::vector<const double*> blocks;
    for (const auto& sv : t.servo) blocks.push_back(sv.data());
    std::vector<double> q0(static_cast<size_t>(n)), late(q.size());
    for (int j = 0; j < n; ++j) q0[static_cast<size_t>(j)] = t.log.position(j, 0);
    const double zero = 0.0, one_tick_s = t.setup.firmware_period_s;
    rollout_arm<double>(t.setup, t.log, blocks, t.payload.data(), one_tick_s, q0.data(),
                        late.data(), &zero);
    const std::vector<double> quiet_late = noisy(t, 0.0, 1, 1.4 * one_tick_s);
    for (int j = 0; j < n; ++j) {
      const double tick = t.setup.servos[static_cast<size_t>(j)].rad_per_tick();
      for (int k = 0; k < t.log.samples; ++k) {
        const size_t i = static_cast<size_t>(j * t.log.samples + k);
        ASSERT_EQ(quiet_late[i], std::round(late[i] / tick) * tick) << j << ", " << k;
      }
    }
    EXPECT_NE(quiet_late, quiet);
  }
  const Truth off = make_truth(2.0, false, false, false, "cool3", false, {{0.0, 2.0}});
  const std::vector<double> q_off = rollout(off, off.servo, off.payload);
  const double tick = off.setup.servos[0].rad_per_tick();
  const double sigma = 0.6 * tick;
  const std::vector<double> a = noisy(off, sigma, 7), b = noisy(off, sigma, 7),
                            c = noisy(off, sigma, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  double sum = 0.0, sum2 = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double e = a[i] - q_off[i];
    sum += e;
    sum2 += e * e;
  }
  const double count = static_cast<double>(a.size());
  const double mean = sum / count, variance = sum2 / count - mean * mean;
  const double expected = sigma * sigma + tick * tick / 12.0;
  std::printf("[ info ] %zu readings: mean %.3f tick, variance %.3f of σ² + tick²/12\n", a.size(),
              mean / tick, variance / expected);
  // 1203 readings: the mean's standard error 0.02 tick, the variance's about 4%.
  EXPECT_LT(std::abs(mean), 0.08 * tick);
  EXPECT_NEAR(variance / expected, 1.0, 0.15);
}

// The expected reading against its definition, summed over the ticks the noise can reach:
// E[round(x + n)] = Σ_m m P(m − ½ < x + n < m + ½), n ~ N(0, σ²) (independent of the Fourier
// series the rollout uses); its derivatives by x and by σ (which the fit frees with
// `--reading-noise fit`) by central differences of that sum.
TEST(ArmRollout, ExpectedReadingIsTheMeanOfTheRoundedNoisyPosition) {
  using Jet = ceres::Jet<double, 1>;
  const auto exact = [](double x, double sigma) {
    const auto cdf = [&](double z) { return 0.5 * std::erfc(-z / (sigma * std::sqrt(2.0))); };
    double mean = 0.0;
    for (int m = static_cast<int>(std::floor(x)) - 12; m <= static_cast<int>(std::floor(x)) + 12;
         ++m) {
      mean += m * (cdf(m + 0.5 - x) - cdf(m - 0.5 - x));
    }
    return mean;
  };
  using Jet2 = ceres::Jet<double, 2>;
  for (double sigma : {kMinReadingNoiseTicks, 0.1, 0.2, 0.33}) {
    double worst = 0.0, worst_slope = 0.0, worst_sigma_slope = 0.0, largest_sigma_slope = 0.0;
    const ExpectedReading<Jet2> reading(Jet2(sigma, 1));
    for (double x = -2.0; x <= 2.0; x += 0.0137) {
      worst = std::max(worst, std::abs(expected_reading_ticks(x, sigma) - exact(x, sigma)));
      const double h = 1e-5;
      const double slope = (exact(x + h, sigma) - exact(x - h, sigma)) / (2.0 * h);
      worst_slope =
          std::max(worst_slope, std::abs(expected_reading_ticks(Jet(x, 0), sigma).v[0] - slope));
      const double sigma_slope = (exact(x, sigma + h) - exact(x, sigma - h)) / (2.0 * h);
      const Jet2 r = reading(Jet2(x, 0));
      EXPECT_NEAR(r.a, expected_reading_ticks(x, sigma), 1e-14);
      worst_sigma_slope = std::max(worst_sigma_slope, std::abs(r.v[1] - sigma_slope));
      largest_sigma_slope = std::max(largest_sigma_slope, std::abs(sigma_slope));
    }
    std::printf(
        "[ info ] sigma %.2f tick: worst error %.2e tick, slope %.2e, slope by sigma %.2e (of "
        "%.2f)\n",
        sigma, worst, worst_slope, worst_sigma_slope, largest_sigma_slope);
    EXPECT_LT(worst, 1e-8) << "sigma " << sigma;
    EXPECT_LT(worst_slope, 1e-5) << "sigma " << sigma;
    EXPECT_GT(largest_sigma_slope, 0.1) << "sigma " << sigma;
    EXPECT_LT(worst_sigma_slope, 1e-5) << "sigma " << sigma;
  }
  // Flat at whole ticks when the noise is small, nearly the identity when it dithers.
  EXPECT_LT(expected_reading_ticks(Jet(3.0, 0), 0.1).v[0], 0.01);
  EXPECT_GT(expected_reading_ticks(Jet(3.5, 0), 0.1).v[0], 3.0);
  EXPECT_NEAR(expected_reading_ticks(0.25, 0.5), 0.25, 3e-3);
  // The noise with the staircase's first harmonic (the encoder is never smoother): the two
  // sawtooths' first sine coefficients agree (−1/2π), the rest is the higher harmonics the
  // staircase lacks (Σ_k≥2 0.5^(k²)/kπ ≈ 0.0102 tick at most).
  double first_expected = 0.0, first_staircase = 0.0, largest_difference = 0.0;
  constexpr int kPoints = 2000;
  for (int i = 0; i < kPoints; ++i) {
    const double x = (i + 0.5) / kPoints, s1 = std::sin(2.0 * std::numbers::pi * x);
    const double e = expected_reading_ticks(x, kStaircaseNoiseTicks), st = staircase_ticks(x);
    first_expected += 2.0 * (e - x) * s1 / kPoints;
    first_staircase += 2.0 * (st - x) * s1 / kPoints;
    largest_difference = std::max(largest_difference, std::abs(e - st));
  }
  EXPECT_NEAR(first_staircase, -1.0 / (2.0 * std::numbers::pi), 1e-9);
  EXPECT_NEAR(first_expected, first_staircase, 1e-9);
  EXPECT_LT(largest_difference, 0.0105);
}

// A plant whose readings are whole ticks without noise (a servo at rest reading one tick): the
// rollout's readings as their expected value (the smallest noise, the encoder's staircase as
// sharp) follow them closer than the continuous position does, on every joint.
TEST(ArmRollout, ExpectedReadingsFollowTheRoundedPlantCloser) {
  const Truth t = make_truth(6.0, false, true, true, "cool3", true);
  Truth staircase = t;
  staircase.setup.encoder = ArmRolloutSetup::Encoder::kStaircase;
  const std::vector<double> qc = rollout(staircase, t.servo, t.payload);
  const std::vector<double> qr = rollout(staircase, t.servo, t.payload, 1e-6);  // the floor
  for (int j = 0; j < t.setup.arm.dof(); ++j) {
    const double ec = rms_error(t, qc, j), er = rms_error(t, qr, j);
    std::printf(
        "[ info ] %s: RMS against the rounded readings %.4f mrad (expected reading), "
        "%.4f (continuous)\n",
        t.robot.arm.joints[static_cast<size_t>(j)].name.c_str(), 1e3 * er, 1e3 * ec);
    EXPECT_LT(er, 0.8 * ec) << "joint " << j;
  }
}

// Jets carry the derivatives of every joint's trajectory: by the payload mass and by the
// shoulder's α and Coulomb friction, against central differences of the double rollout.
TEST(ArmRollout, JetDerivativesMatchCentralDifferences) {
  const Truth t = make_truth(1.0);
  const int n = t.setup.arm.dof();
  using Jet = ceres::Jet<double, 3>;
  std::vector<std::vector<Jet>> servo_j;
  for (const auto& s : t.servo) servo_j.emplace_back(s.begin(), s.end());
  servo_j[1][kArmAlpha].v[1] = 1.0;
  servo_j[1][kArmCoulomb].v[2] = 1.0;
  std::vector<Jet> payload_j(t.payload.begin(), t.payload.end());
  payload_j[kPayloadMass].v[0] = 1.0;
  std::vector<const Jet*> blocks;
  for (const auto& s : servo_j) blocks.push_back(s.data());
  std::vector<Jet> q0(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) q0[static_cast<size_t>(j)] = Jet(t.log.position(j, 0));
  // Without whole ticks, and with the fit's: goals in whole ticks, the encoder's staircase
  // (smooth; exact rounding makes the trajectory piecewise constant in the parameters).
  for (const bool staircase : {false, true}) {
    Truth tu = t;
    tu.setup.quantize = staircase;
    tu.setup.encoder = ArmRolloutSetup::Encoder::kStaircase;
    std::vector<Jet> out(static_cast<size_t>(n * t.log.samples));
    rollout_arm<Jet>(tu.setup, t.log, blocks, payload_j.data(), Jet(0.0), q0.data(), out.data());
    const double h[3] = {1e-6, 1e-7, 1e-7};
    for (int d = 0; d < 3; ++d) {
      auto servo_up = t.servo, servo_down = t.servo;
      auto payload_up = t.payload, payload_down = t.payload;
      if (d == 0) {
        payload_up[kPayloadMass] += h[d];
        payload_down[kPayloadMass] -= h[d];
      } else {
        const int i = d == 1 ? kArmAlpha : kArmCoulomb;
        servo_up[1][static_cast<size_t>(i)] += h[d];
        servo_down[1][static_cast<size_t>(i)] -= h[d];
      }
      const std::vector<double> up = rollout(tu, servo_up, payload_up);
      const std::vector<double> down = rollout(tu, servo_down, payload_down);
      double worst = 0.0, scale = 0.0;
      for (size_t i = 0; i < out.size(); ++i) {
        const double fd = (up[i] - down[i]) / (2 * h[d]);
        worst = std::max(worst, std::abs(out[i].v[d] - fd));
        scale = std::max(scale, std::abs(fd));
      }
      std::printf("[ info ] %s, parameter %d: worst %.3g of %.3g\n",
                  staircase ? "staircase" : "no ticks", d, worst, scale);
      EXPECT_GT(scale, 0.0) << "parameter " << d << " moves nothing";
      EXPECT_LT(worst, 1e-4 * scale) << "parameter " << d << (staircase ? " (staircase)" : "");
    }
  }
}

// The lifted dynamics (LiftedArmDynamics: M and h in small Jets of their own inputs, carried to
// the outer derivatives by the chain rule) give the same trajectory and derivatives as the
// dynamics evaluated in the outer Jets themselves, over a log with torque off (stiction, the
// coupled dry friction) and with derivatives by a servo parameter, the payload's mass and
// centre of mass, an armature and an initial position: every quantity the inner Jets carry.
TEST(ArmRollout, LiftedDynamicsMatchTheDirectJets) {
  const Truth t = make_truth(2.0, false, true);
  const int n = t.setup.arm.dof();
  ASSERT_EQ(n, 3);
  using Jet = ceres::Jet<double, 6>;
  std::vector<std::vector<Jet>> servo_j;
  for (const auto& s : t.servo) servo_j.emplace_back(s.begin(), s.end());
  servo_j[2][kArmAlpha].v[0] = 1.0;
  servo_j[1][kArmArmature].v[1] = 1.0;
  std::vector<Jet> payload_j(t.payload.begin(), t.payload.end());
  payload_j[kPayloadMass].v[2] = 1.0;
  payload_j[kPayloadComX].v[3] = 1.0;
  payload_j[kPayloadComZ].v[4] = 1.0;
  std::vector<const Jet*> blocks;
  for (const auto& s : servo_j) blocks.push_back(s.data());
  std::vector<Jet> q0(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) q0[static_cast<size_t>(j)] = Jet(t.log.position(j, 0));
  q0[1].v[5] = 1.0;
  std::vector<Jet> direct(static_cast<size_t>(n * t.log.samples)), lifted(direct.size());
  rollout_arm<Jet>(t.setup, t.log, blocks, payload_j.data(), Jet(0.002), q0.data(), direct.data());
  rollout_arm<Jet, 3>(t.setup, t.log, blocks, payload_j.data(), Jet(0.002), q0.data(),
                      lifted.data());
  for (int d = 0; d < 6; ++d) {
    double worst = 0.0, scale = 0.0, value = 0.0;
    for (size_t i = 0; i < direct.size(); ++i) {
      worst = std::max(worst, std::abs(lifted[i].v[d] - direct[i].v[d]));
      scale = std::max(scale, std::abs(direct[i].v[d]));
      value = std::max(value, std::abs(lifted[i].a - direct[i].a));
    }
    EXPECT_GT(scale, 0.0) << "derivative " << d << " moves nothing";
    EXPECT_LT(worst, 1e-9 * scale) << "derivative " << d;
    EXPECT_LT(value, 1e-12) << "derivative " << d;
  }
  EXPECT_THROW((rollout_arm<Jet, 2>(t.setup, t.log, blocks, payload_j.data(), Jet(0.002), q0.data(),
                                    lifted.data())),
               std::logic_error);
}

// The fit's residual block (ArmCost: only the free parameters in its Jets) against Ceres' own
// automatic differentiation of the same rollout over every entry of every block: the same
// residuals and Jacobian, the held Stribeck velocities' columns zero.
template <int N>
struct PlainArmResidual {
  const Truth* t;
  template <typename T>
  bool operator()(const T* servo, const T* payload, const T* delay, const T* q0, const T* noise,
                  const T* offset, T* r) const {
    std::vector<const T*> blocks;
    for (int j = 0; j < N; ++j) blocks.push_back(servo + kArmServoParams * j);
    std::vector<T> q(static_cast<size_t>(N * t->log.samples));
    rollout_arm<T>(t->setup, t->log, blocks, payload, delay[0], q0, q.data(), noise, offset);
    for (size_t i = 0; i < q.size(); ++i) r[i] = q[i] - T(t->log.position_rad[i]);
    return true;
  }
};

// `noise` [rad]: the reading noise block's value (0: continuous readings, its column zero).
template <int N>
void expect_arm_cost_matches_autodiff(const std::string& robot, double noise = 0.0) {
  Truth t = make_truth(1.5, false, true, false, robot);
  t.setup.encoder = ArmRolloutSetup::Encoder::kStaircase;  // the fit's
  const int n = t.setup.arm.dof();
  ASSERT_EQ(n, N);
  std::unique_ptr<ceres::CostFunction> ours(make_arm_cost(n, t.setup, t.log));
  ASSERT_NE(ours, nullptr);
  ceres::AutoDiffCostFunction<PlainArmResidual<N>, ceres::DYNAMIC, N * kArmServoParams,
                              kArmPayloadParams, 1, N, 1, N>
      reference(new PlainArmResidual<N>{&t}, N * t.log.samples);
  ASSERT_EQ(ours->parameter_block_sizes(), reference.parameter_block_sizes());
  ASSERT_EQ(ours->num_residuals(), reference.num_residuals());
  std::vector<double> servo;
  for (const auto& s : t.servo) servo.insert(servo.end(), s.begin(), s.end());
  std::vector<double> q0;
  for (int j = 0; j < n; ++j) q0.push_back(t.log.position(j, 0) + 0.001);
  const double delay = 0.0015;
  std::vector<double> offset;  // encoder offsets of a few mrad, both signs
  for (int j = 0; j < n; ++j) offset.push_back(0.004 * (j % 2 == 0 ? 1.0 : -1.0) * (1 + j));
  const double* params[] = {servo.data(), t.payload.data(), &delay,
                            q0.data(),    &noise,           offset.data()};
  const size_t m = static_cast<size_t>(ours->num_residuals());
  const std::vector<int> sizes = {N * kArmServoParams, kArmPayloadParams, 1, N, 1, N};
  std::vector<std::vector<double>> ja(6), jb(6);
  double* pa[6];
  double* pb[6];
  for (size_t b = 0; b < 6; ++b) {
    ja[b].assign(m * static_cast<size_t>(sizes[b]), -1.0);
    jb[b].assign(ja[b].size(), -2.0);
    pa[b] = ja[b].data();
    pb[b] = jb[b].data();
  }
  std::vector<double> ra(m), rb(m), rc(m);
  ASSERT_TRUE(ours->Evaluate(params, ra.data(), pa));
  ASSERT_TRUE(reference.Evaluate(params, rb.data(), pb));
  ASSERT_TRUE(ours->Evaluate(params, rc.data(), nullptr));  // the double rollout
  for (size_t i = 0; i < m; ++i) {
    EXPECT_NEAR(ra[i], rb[i], 1e-12) << "residual " << i;
    EXPECT_NEAR(rc[i], rb[i], 1e-12) << "residual " << i;
  }
  for (size_t b = 0; b < 6; ++b) {
    for (int c = 0; c < sizes[b]; ++c) {
      // Held or unused: the Stribeck velocities, the noise with continuous readings, the offset
      // of a joint nothing in the dynamics depends on the angle of (a vertical first axis).
      bool nothing_depends = b == 5;
      for (size_t i = 0; i < m && nothing_depends; ++i)
        nothing_depends = jb[b][i * static_cast<size_t>(sizes[b]) + static_cast<size_t>(c)] == 0.0;
      const bool held = (b == 0 && c % kArmServoParams == kArmStribeckV) ||
                        (b == 4 && noise <= 0) || nothing_depends;
      double worst = 0.0, scale = 0.0;
      for (size_t i = 0; i < m; ++i) {
        const double a = ja[b][i * static_cast<size_t>(sizes[b]) + static_cast<size_t>(c)];
        const double r = jb[b][i * static_cast<size_t>(sizes[b]) + static_cast<size_t>(c)];
        if (held) {
          worst = std::max(worst, std::abs(a));
        } else {
          worst = std::max(worst, std::abs(a - r));
          scale = std::max(scale, std::abs(r));
        }
      }
      if (held) {
        EXPECT_EQ(worst, 0.0) << "block " << b << " column " << c << " (held or unused)";
      } else {
        EXPECT_GT(scale, 0.0) << "block " << b << " column " << c;
        EXPECT_LE(worst, 1e-9 * scale) << robot << " block " << b << " column " << c;
      }
    }
  }
}

TEST(ArmCost, MatchesCeresAutomaticDifferentiationOfTheRollout) {
  expect_arm_cost_matches_autodiff<3>("cool3");
}

// With the readings in whole ticks after 0.15 tick of noise: the noise's column too.
TEST(ArmCost, MatchesCeresAutomaticDifferentiationWithTheReadingNoise) {
  expect_arm_cost_matches_autodiff<3>("cool3", 0.15 * 2.0 * std::numbers::pi / 4096.0);
}

// The six-joint instantiation (arm_cost_large.cpp) on arm6: the same check.
TEST(ArmCost, MatchesCeresAutomaticDifferentiationOnSixJoints) {
  expect_arm_cost_matches_autodiff<6>("arm6");
}

}  // namespace
}  // namespace smc::identify::detail
