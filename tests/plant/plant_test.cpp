// Behaviour of the simulated arm: stiction, torque off, quantisation, bus latency, seeded noise
// and independence of parallel simulations.
#include "smc/plant/plant.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include "smc/common/error.h"
#include "smc/plant/dynamics.h"
#include "smc/plant/recorder.h"
#include "smc/plant/servo_model.h"
#include "test_util.h"

namespace smc::plant {
namespace {

TEST(Stiction, JointAtRestBelowBreakawayTorqueDoesNotCreep) {
  const PlantModel model(load_robot("pendulum1"));
  const double tau_s = model.robot().servos[0].servo.motor.friction.static_nm;
  Plant plant(model);
  plant.set_torque_enabled(0, false);
  JointVectord torque(1);
  torque << 0.95 * tau_s;
  plant.set_external_torque(torque);
  plant.advance_to(3.0);
  EXPECT_LT(std::abs(plant.position_rad()[0]), 1e-12);
  EXPECT_LT(std::abs(plant.velocity_rad_s()[0]), 1e-12);
  // The friction torque balances the applied torque exactly.
  EXPECT_NEAR(plant.friction_torque_nm()[0], -0.95 * tau_s, 1e-9);
  torque << 1.05 * tau_s;
  plant.set_external_torque(torque);
  plant.advance_to(4.0);
  EXPECT_GT(plant.position_rad()[0], 1e-3);
}

TEST(Stiction, CoupledJointsStayAtRestUnderSmallTorques) {
  RobotDescription robot = load_robot("planar2");
  const PlantModel model(robot);
  Plant plant(model);
  plant.set_torque_enabled(0, false);
  plant.set_torque_enabled(1, false);
  const double tau_s = robot.servos[0].servo.motor.friction.static_nm;
  JointVectord torque(2);
  torque << 0.5 * tau_s, -0.5 * tau_s;
  plant.set_external_torque(torque);
  plant.advance_to(2.0);
  EXPECT_LT(plant.position_rad().cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Stiction, SlidingJointFeelsCoulombPlusViscousFriction) {
  const PlantModel model(load_robot("pendulum1"));
  const FrictionParams<>& f = model.robot().servos[0].servo.motor.friction;
  Plant plant(model);
  plant.set_torque_enabled(0, false);
  JointVectord q0(1), qd0(1);
  q0 << 0.0;
  qd0 << 2.0;
  plant.reset(q0, qd0);
  plant.set_torque_enabled(0, false);
  const double v = plant.velocity_rad_s()[0];
  plant.step();
  // Dry part at the start velocity; the viscous part at the integrator's mean velocity.
  const double dv = plant.velocity_rad_s()[0] - v;
  EXPECT_NEAR(plant.friction_torque_nm()[0], -sliding_friction_nm(f, v),
              f.viscous_nm_s_per_rad * std::abs(dv) + 1e-12);
  EXPECT_LT(std::abs(plant.friction_torque_nm()[0] + sliding_friction_nm(f, v)),
            0.01 * sliding_friction_nm(f, v));
}

// A yaw joint about the vertical is cyclic: its generalised momentum p₀ = (M(q) q̇)₀ changes by
// the torque on it alone, whatever the other joints do. cool3's base coasts (torque off, no
// viscous friction, dry friction flat at τ_c, never near rest) while the shoulder servos a
// sine against a strong friction of its own and the elbow holds still (so that the friction
// is solved implicitly in every step): p₀ must lose τ_c T over T. The other joints' friction
// impulses reach the base through the solve's inverse mass matrix, and only an exact one
// leaves p₀ alone. Measured at ten steps per tick: +0.006% (the step's own error, +0.09% at one
// step); with the matrix refreshed every 0.01 rad instead of every 1e-6, +0.021%.
TEST(Stiction, ACoastingYawLosesExactlyItsDryFrictionImpulse) {
  PlantOptions o;
  o.quantize = false;
  o.substeps_per_tick = 10;
  RobotDescription robot = load_robot("cool3");
  ASSERT_EQ(robot.arm.joints[0].name, "base_yaw");
  const PlantModel probe_model(robot, o);
  const JointVectord q0 = Eigen::Map<const JointVectord>(robot.home_rad.data(), 3);
  JointVectord v0 = JointVectord::Zero(3);
  v0[0] = 2.0;
  const double p_start = (mass_matrix<double>(probe_model.arm(), q0) * v0)[0];
  const double duration_s = 0.5;
  const double tau_c = 0.5 * p_start / duration_s;  // half the momentum lost: never near rest
  robot.servos[0].servo.motor.friction = {tau_c, tau_c, 0.1, 0.0};
  for (size_t j : {1u, 2u}) robot.servos[j].servo.motor.friction = {0.2, 0.3, 0.05, 0.0};
  const PlantModel model(robot, o);
  Plant plant(model);
  plant.reset(q0, v0);
  plant.set_torque_enabled(0, false);
  JointVectord goal = q0;
  double v_min = v0[0];
  while (plant.time_s() < duration_s - 1e-12) {
    const double t = plant.time_s();
    goal[1] = q0[1] + 0.5 * std::sin(2.0 * std::numbers::pi * 1.3 * t);
    plant.set_goal_positions(goal);
    plant.step();
    v_min = std::min(v_min, plant.velocity_rad_s()[0]);
  }
  ASSERT_GT(v_min, 0.3);  // slid all along
  const double p_end =
      (mass_matrix<double>(model.arm(), plant.position_rad()) * plant.velocity_rad_s())[0];
  const double lost = p_start - p_end, expected = tau_c * plant.time_s();
  std::printf("[ info ] p0 lost %.6g against tau_c T %.6g (%+.4f%%)\n", lost, expected,
              100.0 * (lost / expected - 1.0));
  EXPECT_NEAR(lost, expected, 1e-4 * expected);
}

// After a torque-off interval the goals written blend from where the joint is read to the
// trajectory's (TorqueOnBlend, `--torque-on-blend`): cool3's base coasting 0.5 s off a fast
// multi-sine. The blended log starts the base's goal at its reading as the torque comes on and
// writes the trajectory's from the blend's end on; before the interval it is the same log. The
// servo then drives back without the jolt of the goal at once (measured: 0.168 rad off its
// goal, |duty| up to 0.77 at once, 0.11 blended over 0.3 s).
TEST(TorqueOnBlend, TheGoalsAfterAnIntervalStartWhereTheJointIsAndReachTheTrajectory) {
  const RobotDescription robot = load_robot("cool3");
  const PlantModel model(robot);
  ExcitationSpec spec;
  spec.center_rad = robot.home_rad;
  spec.amplitude_rad = excitation_amplitudes(robot.arm, 0.4, {});
  spec.frequencies_hz = {0.3, 0.7, 1.1};
  spec.duration_s = 3.0;
  const auto trajectory = make_excitation(spec);
  OpenLoopOptions oo;
  oo.torque_off = {{1.0, 1.5, {"base_yaw"}}};
  const ServoLog snap = record_open_loop(model, *trajectory, oo);
  oo.torque_on_blend_s = 0.3;
  const ServoLog blend = record_open_loop(model, *trajectory, oo);
  ASSERT_EQ(blend.size(), snap.size());
  EXPECT_EQ(blend.metadata.at("torque_on_blend_s"), "0.3");
  const JointChannels &b = blend.joints[0], &s = snap.joints[0];
  const size_t on = 300, end = 360;  // 1.5 s: the first row with torque on; 1.8 s: the blend's end
  ASSERT_EQ(b.torque_enable[on - 1], 0.0);
  ASSERT_EQ(b.torque_enable[on], 1.0);
  for (size_t k = 0; k < on; ++k) {
    ASSERT_EQ(b.goal_rad[k], s.goal_rad[k]) << k;
    ASSERT_EQ(b.position_rad[k], s.position_rad[k]) << k;
  }
  EXPECT_EQ(b.goal_rad[on], b.position_rad[on]);  // where the joint was read
  const double gap = s.goal_rad[on] - b.position_rad[on];
  for (size_t k = on; k < end; ++k) {  // between the reading and the trajectory's goal
    const double w = (b.goal_rad[k] - b.position_rad[on]) / (s.goal_rad[k] - b.position_rad[on]);
    EXPECT_GE(w, -1e-12) << k;
    EXPECT_LE(w, 1.0 + 1e-12) << k;
  }
  for (size_t k = end; k < blend.size(); ++k) ASSERT_EQ(b.goal_rad[k], s.goal_rad[k]) << k;
  double peak_snap = 0.0, peak_blend = 0.0;
  for (size_t k = on; k < end; ++k) {
    peak_snap = std::max(peak_snap, std::abs(s.duty[k]));
    peak_blend = std::max(peak_blend, std::abs(b.duty[k]));
  }
  const double limit = robot.servos[0].servo.firmware.duty_max();
  std::printf(
      "[ info ] the base %.3f rad from its goal as its torque comes on: |duty| up to %.3f at "
      "once, %.3f blended over 0.3 s (limit %.3f)\n",
      gap, peak_snap, peak_blend, limit);
  EXPECT_GT(std::abs(gap), 0.05);     // it coasted off its goal
  EXPECT_GT(peak_snap, 0.5 * limit);  // the goal at once: a jolt
  EXPECT_LT(peak_blend, 0.25 * peak_snap);
  oo.torque_on_blend_s = std::nan("");
  EXPECT_THROW(record_open_loop(model, *trajectory, oo), InputError);
}

TEST(TorqueOff, FreeJointSwingsAsAPendulumWithNoMotorTorque) {
  PlantOptions o;
  o.friction_enabled = false;
  const PlantModel model(load_robot("pendulum1"), o);
  Plant plant(model);
  JointVectord q0(1), zero = JointVectord::Zero(1);
  q0 << 0.05;
  plant.reset(q0, zero);
  plant.set_torque_enabled(0, false);
  EXPECT_FALSE(plant.torque_enabled(0));
  // Small-angle period 2π sqrt(J / (m g l)); find it from the zero crossings.
  const ArmJoint& j = model.arm().joints[0];
  const double inertia =
      j.effective_inertia_kg_m2()(1, 1) + j.link.mass_kg * j.link.com_m.squaredNorm();
  const double period = 2 * std::numbers::pi * std::sqrt(inertia / (j.link.mass_kg * 9.81 * 0.1));
  std::vector<double> crossings;
  double previous = plant.position_rad()[0];
  while (plant.time_s() < 3.0) {
    plant.step();
    EXPECT_EQ(plant.motor_torque_nm()[0], 0.0);
    EXPECT_EQ(plant.duty()[0], 0.0);
    const double q = plant.position_rad()[0];
    if (previous > 0.0 && q <= 0.0) crossings.push_back(plant.time_s());
    previous = q;
  }
  ASSERT_GE(crossings.size(), 2u);
  EXPECT_NEAR(crossings[1] - crossings[0], period, 0.01 * period);
}

TEST(Measurement, IsQuantisedToTicksAndVelocityUnits) {
  const PlantModel model(load_robot("cool3"));
  Plant plant(model);
  JointVectord goal(3);
  goal << 0.3, 0.9, 0.4;
  plant.set_goal_positions(goal);
  for (int k = 0; k < 500; ++k) {
    plant.step();
    const Measurement& m = plant.measurement();
    for (int i = 0; i < 3; ++i) {
      const ServoModel& s = model.robot().servos[i].servo;
      const double ticks = m.position_rad[i] / s.rad_per_tick();
      const double units = m.velocity_rad_s[i] / s.velocity_unit_rad_s;
      EXPECT_NEAR(ticks, std::round(ticks), 1e-6);
      EXPECT_NEAR(units, std::round(units), 1e-6);
    }
  }
}

TEST(Measurement, StartsAtTheInitialStateBeforeAnyStep) {
  PlantOptions o;
  o.bus_latency_s = 0.004;
  o.quantize = false;
  const PlantModel model(load_robot("cool3"), o);
  Plant plant(model);
  JointVectord q0(3), qd0(3);
  q0 << 0.1, 0.6, 0.9;
  qd0 << 0.0, 0.2, 0.0;
  plant.reset(q0, qd0);
  EXPECT_EQ(plant.measurement().position_rad, q0);
  EXPECT_EQ(plant.measurement().velocity_rad_s, qd0);
  plant.step();
  EXPECT_EQ(plant.measurement().position_rad, q0);  // still the initial state, 4 ms later
}

TEST(Measurement, ArrivesOneBusLatencyLate) {
  PlantOptions o;
  o.bus_latency_s = 0.003;
  o.quantize = false;
  const PlantModel model(load_robot("pendulum1"), o);
  Plant plant(model);
  JointVectord goal(1);
  goal << 0.3;
  plant.set_goal_positions(goal);
  std::vector<double> history;
  for (int k = 0; k < 200; ++k) {
    plant.step();
    history.push_back(plant.position_rad()[0]);
    if (k >= 3) {
      EXPECT_NEAR(plant.measurement().sample_time_s, plant.time_s() - 0.003, 1e-12);
      EXPECT_EQ(plant.measurement().position_rad[0], history[k - 3]);
    }
  }
}

std::vector<double> noisy_run(std::uint64_t seed) {
  PlantOptions o;
  o.seed = seed;
  o.position_noise_rad = 0.002;
  o.velocity_noise_rad_s = 0.05;
  const PlantModel model(load_robot("cool3"), o);
  Plant plant(model);
  std::vector<double> out;
  JointVectord goal(3);
  for (int k = 0; k < 400; ++k) {
    goal << 0.2 * std::sin(0.01 * k), 0.6 + 0.2 * std::cos(0.01 * k), 0.9;
    plant.set_goal_positions(goal);
    plant.step();
    for (int i = 0; i < 3; ++i) out.push_back(plant.measurement().position_rad[i]);
  }
  return out;
}

TEST(Determinism, SameSeedSameRunOtherSeedOtherNoise) {
  EXPECT_EQ(noisy_run(5), noisy_run(5));
  EXPECT_NE(noisy_run(5), noisy_run(6));
}

TEST(Determinism, ParallelSimulationsOfOneModelAreIndependent) {
  const std::vector<double> expected = noisy_run(9);
  std::vector<double> a, b;
  std::thread ta([&] { a = noisy_run(9); });
  std::thread tb([&] { b = noisy_run(9); });
  ta.join();
  tb.join();
  EXPECT_EQ(a, expected);
  EXPECT_EQ(b, expected);
}

// encoder_noise_in_firmware: the firmware's duty at each tick is the firmware law applied to
// the very reading the host got one tick before (latency 0), noise and all; by default the
// firmware sees the noise-free position instead, so the same check fails on some ticks. With
// no noise the option changes nothing.
std::vector<double> encoder_run(bool in_firmware, double noise_rad, int* mismatches) {
  PlantOptions o;
  o.bus_latency_s = 0.0;
  o.position_noise_rad = noise_rad;
  o.encoder_noise_in_firmware = in_firmware;
  o.seed = 3;
  const PlantModel model(load_robot("pendulum1"), o);
  const ServoModel& s = model.robot().servos[0].servo;
  Plant plant(model);
  FirmwareState<double> firmware;  // the law's state, fed with the host's readings
  std::vector<double> out;
  JointVectord goal(1);
  *mismatches = 0;
  for (int k = 0; k < 2000; ++k) {
    goal << 0.3 * std::sin(0.004 * k);
    plant.set_goal_positions(goal);
    const double reading = plant.measurement().position_rad[0];
    const double goal_register = std::round(goal[0] / s.rad_per_tick()) * s.rad_per_tick();
    const double expected = firmware_duty(s, firmware, goal_register, reading, true);
    plant.step();
    if (plant.duty()[0] != expected) ++*mismatches;
    out.push_back(plant.position_rad()[0]);
  }
  return out;
}

TEST(EncoderNoise, TheFirmwareReadsWhatTheHostReadsWhenTold) {
  int on = 0, off = 0, quiet_on = 0, quiet_off = 0;
  const double tick = load_robot("pendulum1").servos[0].servo.rad_per_tick();
  encoder_run(true, tick, &on);
  encoder_run(false, tick, &off);
  EXPECT_EQ(on, 0);
  EXPECT_GT(off, 200);  // of 2000 ticks: a reading one tick noisy is often off by a tick
  EXPECT_EQ(encoder_run(true, 0.0, &quiet_on), encoder_run(false, 0.0, &quiet_off));
  EXPECT_EQ(quiet_on, 0);
  EXPECT_EQ(quiet_off, 0);
}

// A trajectory moved by a constant per joint (the same goals in another frame).
class ShiftedTrajectory : public Trajectory {
 public:
  ShiftedTrajectory(const Trajectory& base, JointVectord shift) : base_(base), shift_(shift) {}
  int dof() const override { return base_.dof(); }
  double duration_s() const override { return base_.duration_s(); }
  void sample(double t_s, TrajectorySample& out) const override {
    base_.sample(t_s, out);
    out.position_rad += shift_;
  }

 private:
  const Trajectory& base_;
  JointVectord shift_;
};

// encoder_offset_rad: an arm whose encoders read its angles plus whole ticks (13 ticks on the
// shoulder, −9 on the elbow, 5 on the base), driven in that frame, is the calibrated arm driven
// with the goals less the offsets: the same motion, sample for sample, its readings and goals
// moved by exactly the offsets, noise in the firmware and all (the same seed). It starts where
// its encoders read the first goal. And offsets are refused, naming the field, when there are
// not one per joint or one is beyond ±0.5 rad.
TEST(EncoderOffset, IsTheCalibratedArmDrivenInItsReadingsFrame) {
  const RobotDescription robot = load_robot("cool3");
  const double tick = robot.servos[0].servo.rad_per_tick();
  JointVectord offset(3);
  offset << 5 * tick, 13 * tick, -9 * tick;
  ExcitationSpec spec;
  spec.center_rad = robot.home_rad;
  spec.amplitude_rad = excitation_amplitudes(robot.arm, 0.4, {});
  spec.frequencies_hz = {0.3, 0.7, 1.1};
  spec.duration_s = 3.0;
  const std::unique_ptr<Trajectory> goals = make_excitation(spec);
  PlantOptions o;
  o.position_noise_rad = 1e-4;
  o.encoder_noise_in_firmware = true;
  o.seed = 7;
  PlantOptions off = o;
  off.encoder_offset_rad = {offset[0], offset[1], offset[2]};
  const PlantModel miscalibrated(robot, off), calibrated(robot, o);
  const ShiftedTrajectory less(*goals, -offset);
  OpenLoopOptions record;
  record.torque_off = {{1.5, 1.7, {"elbow"}}};
  const ServoLog a = record_open_loop(miscalibrated, *goals, record);
  const ServoLog b = record_open_loop(calibrated, less, record);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 500u);
  double moved = 0.0;
  for (size_t j = 0; j < 3; ++j) {
    EXPECT_NEAR(a.joints[j].position_rad[0], a.joints[j].goal_rad[0], 0.5 * tick) << j;
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_NEAR(a.joints[j].position_rad[k], b.joints[j].position_rad[k] + offset[j], 1e-9)
          << "joint " << j << " sample " << k;
      ASSERT_NEAR(a.joints[j].goal_rad[k], b.joints[j].goal_rad[k] + offset[j], 1e-9);
      ASSERT_EQ(a.joints[j].duty[k], b.joints[j].duty[k]) << "joint " << j << " sample " << k;
      moved = std::max(moved, std::abs(a.joints[j].position_rad[k] - a.joints[j].position_rad[0]));
    }
  }
  EXPECT_GT(moved, 0.1);  // the arm moved: the comparison is not of two resting arms
  EXPECT_EQ(a.metadata.at("encoder_offset_rad.shoulder"), fmt::format("{}", offset[1]));
  for (const std::vector<double>& bad :
       {std::vector<double>{0.1, 0.2}, std::vector<double>{0.0, 0.6, 0.0},
        std::vector<double>{0.0, std::nan(""), 0.0}}) {
    PlantOptions wrong = o;
    wrong.encoder_offset_rad = bad;
    try {
      const PlantModel m(robot, wrong);
      ADD_FAILURE() << "accepted " << bad.size() << " offsets";
    } catch (const PlantOptionsError& e) {
      EXPECT_EQ(e.field, "encoder_offset_rad");
    }
  }
}

TEST(PlantOptions, ValidateNamesTheBadField) {
  PlantOptions o;
  o.bus_latency_s = -1.0;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bus_latency_s"), std::string::npos);
  }
}

}  // namespace
}  // namespace smc::plant

namespace smc::plant {
namespace {

class FrictionDissipation : public ::testing::TestWithParam<const char*> {};

TEST_P(FrictionDissipation, FreeArmWithFrictionNeverGainsEnergyAndComesToRest) {
  // Servos off, friction on: mechanical energy can only decrease. Step-to-step rises come only
  // from the integrator's error and the slightly stale inverse mass of the friction solve;
  // summed over the run they stay below 0.1% of what friction dissipates. The arm ends at
  // rest, sticking.
  PlantOptions o;
  o.servos_enabled = false;
  o.quantize = false;
  RobotDescription robot = load_robot(GetParam());
  for (auto& s : robot.servos) {  // strong friction so that the arm stops within the run
    s.servo.motor.friction = {0.6, 0.8, 0.1, 0.05};
  }
  const PlantModel model(robot, o);
  Plant plant(model);
  std::mt19937_64 rng(31);
  JointVectord q0 = JointVectord::Zero(model.dof());
  for (int i = 0; i < model.dof(); ++i) q0[i] = model.robot().home_rad[i];
  plant.reset(q0, test::random_vector(model.dof(), rng, 2.0));
  auto energy = [&] {
    return kinetic_energy_j(model.arm(), plant.position_rad(), plant.velocity_rad_s()) +
           potential_energy_j(model.arm(), plant.position_rad());
  };
  const double e0 = energy();
  double previous = e0, rise = 0.0;
  while (plant.time_s() < 6.0) {
    plant.step();
    const double e = energy();
    rise += std::max(0.0, e - previous);
    previous = e;
  }
  EXPECT_GT(e0 - previous, 1e-3);
  EXPECT_LT(rise, 1e-3 * (e0 - previous));
  EXPECT_LT(plant.velocity_rad_s().cwiseAbs().maxCoeff(), 1e-9);
  const JointVectord q_end = plant.position_rad();
  plant.advance_to(7.0);
  EXPECT_EQ(plant.position_rad(), q_end);  // no creep once stuck
}

INSTANTIATE_TEST_SUITE_P(Presets, FrictionDissipation,
                         ::testing::Values("planar2", "cool3", "arm6"));

}  // namespace
}  // namespace smc::plant

namespace smc::plant {
namespace {

// The arm with torque off and narrow joint limits (±0.4 rad around home): gravity drives the
// loaded joints onto their end stops.
RobotDescription with_narrow_limits(const char* preset) {
  RobotDescription robot = load_robot(preset);
  for (int i = 0; i < robot.arm.dof(); ++i) {
    auto& j = robot.arm.joints[static_cast<size_t>(i)];
    j.lower_rad = robot.home_rad[i] - 0.4;
    j.upper_rad = robot.home_rad[i] + 0.4;
  }
  return robot;
}

class EndStops : public ::testing::TestWithParam<const char*> {};

TEST_P(EndStops, AFallingArmStopsOnItsLimitsWithoutGainingEnergy) {
  // Servos off, friction off: between impacts energy is conserved up to the integrator's
  // error, each impact takes energy away, and the arm never passes a limit. The reference for
  // the integrator's error is the same arm without stops (limits open).
  PlantOptions o;
  o.servos_enabled = false;
  o.friction_enabled = false;
  o.quantize = false;
  o.end_stops = true;
  const RobotDescription robot = with_narrow_limits(GetParam());
  RobotDescription open_robot = robot;
  for (auto& j : open_robot.arm.joints) {
    j.lower_rad = -1e9;
    j.upper_rad = 1e9;
  }
  std::mt19937_64 rng(7);
  const JointVectord qd0 = test::random_vector(robot.arm.dof(), rng, 3.0);
  struct Run {
    double e0, e_end, worst_rise, worst_excess;
    int impacts;
  };
  auto run = [&](const RobotDescription& r) {
    const PlantModel model(r, o);
    Plant plant(model);
    JointVectord q0 = JointVectord::Zero(model.dof());
    for (int i = 0; i < model.dof(); ++i) q0[i] = r.home_rad[i];
    plant.reset(q0, qd0);
    auto energy = [&] {
      return kinetic_energy_j(model.arm(), plant.position_rad(), plant.velocity_rad_s()) +
             potential_energy_j(model.arm(), plant.position_rad());
    };
    Run out{energy(), 0.0, 0.0, 0.0, 0};
    while (plant.time_s() < 3.0) {
      plant.step();
      out.worst_rise = std::max(out.worst_rise, energy() - out.e0);
      for (int i = 0; i < model.dof(); ++i) {
        const auto& j = r.arm.joints[static_cast<size_t>(i)];
        const double qi = plant.position_rad()[i];
        out.worst_excess = std::max({out.worst_excess, qi - j.upper_rad, j.lower_rad - qi});
        out.impacts += qi == j.upper_rad || qi == j.lower_rad;
      }
    }
    out.e_end = energy();
    return out;
  };
  const Run stops = run(robot), free = run(open_robot);
  EXPECT_EQ(free.impacts, 0);
  EXPECT_EQ(stops.worst_excess, 0.0);  // never beyond a limit
  EXPECT_GT(stops.impacts, 0);
  EXPECT_LT(stops.e_end, stops.e0 - 1e-3);  // the impacts took energy away [J]
  // The energy never rises above its start by more than twice the free arm's integration
  // error (or 0.1% of the start energy).
  EXPECT_LT(stops.worst_rise, std::max(2.0 * free.worst_rise, 1e-3 * std::abs(stops.e0)))
      << "free arm's worst rise " << free.worst_rise;
}

TEST_P(EndStops, MakeNoDifferenceInsideTheLimits) {
  // The default posture, servos holding it: no joint reaches a limit (±3 rad around home), so
  // the runs with and without end stops are identical bit for bit.
  RobotDescription robot = load_robot(GetParam());
  for (int i = 0; i < robot.arm.dof(); ++i) {
    robot.arm.joints[static_cast<size_t>(i)].lower_rad = robot.home_rad[i] - 3.0;
    robot.arm.joints[static_cast<size_t>(i)].upper_rad = robot.home_rad[i] + 3.0;
  }
  PlantOptions with, without;
  with.end_stops = true;
  const PlantModel m1(robot, with), m2(robot, without);
  Plant a(m1), b(m2);
  JointVectord goal = JointVectord::Zero(m1.dof());
  for (int i = 0; i < m1.dof(); ++i) goal[i] = robot.home_rad[i] + 0.3;
  a.set_goal_positions(goal);
  b.set_goal_positions(goal);
  a.advance_to(1.0);
  b.advance_to(1.0);
  EXPECT_EQ(a.position_rad(), b.position_rad());
  EXPECT_EQ(a.velocity_rad_s(), b.velocity_rad_s());
}

class EndStopsUnderGravity : public EndStops {};

TEST_P(EndStopsUnderGravity, AJointHeldAgainstItsStopRestsThere) {
  // Torque off with friction: the arm falls and settles on its stops (or by stiction inside
  // them). A joint pushed onto a stop is held exactly on it, at rest. The stops are solved as
  // bilateral holds together with stiction, so the reaction they pass to joints without a
  // gravity load (arm6's vertical axes) can leave those creeping at ~1e-5 rad/s — far below
  // one tick (1.5 mrad) over the seconds an arm waits for the runtime; asserted here.
  PlantOptions o;
  o.end_stops = true;
  const RobotDescription robot = with_narrow_limits(GetParam());
  const PlantModel model(robot, o);
  Plant plant(model);
  for (int i = 0; i < model.dof(); ++i) plant.set_torque_enabled(i, false);
  plant.advance_to(3.0);
  const JointVectord q = plant.position_rad();
  plant.advance_to(4.0);
  int on_stop = 0;
  for (int i = 0; i < model.dof(); ++i) {
    const auto& j = robot.arm.joints[static_cast<size_t>(i)];
    EXPECT_GE(q[i], j.lower_rad);
    EXPECT_LE(q[i], j.upper_rad);
    if (q[i] == j.lower_rad || q[i] == j.upper_rad) {
      ++on_stop;
      EXPECT_EQ(plant.position_rad()[i], q[i]) << "joint " << i << " left its stop";
      EXPECT_EQ(plant.velocity_rad_s()[i], 0.0) << "joint " << i;
    }
    EXPECT_LT(std::abs(plant.position_rad()[i] - q[i]), 1e-4) << "joint " << i;
    EXPECT_LT(std::abs(plant.velocity_rad_s()[i]), 1e-4) << "joint " << i;
  }
  EXPECT_GT(on_stop, 0);
}

INSTANTIATE_TEST_SUITE_P(Presets, EndStops, ::testing::Values("planar2", "cool3", "arm6"));
// planar2 moves in a horizontal plane: nothing pushes it onto a stop.
INSTANTIATE_TEST_SUITE_P(Presets, EndStopsUnderGravity, ::testing::Values("cool3", "arm6"));

}  // namespace
}  // namespace smc::plant
