// Torque-to-position converters (SPEC §3): the static converter reproduces the requested
// torque through the servo firmware model within one tick's worth of torque; clamps and flags;
// and under bus latency the dynamic converter tracks torque better than the static one.
#include "smc/control/converter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "smc/plant/dynamics.h"
#include "smc/plant/plant.h"

namespace smc::control {
namespace {

TEST(StaticConverter, ReproducesTheRequestedTorqueThroughTheServoWithinOneTick) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const ConverterParams p = make_converter(robot, ConverterKind::kStatic, 0.0);
  std::mt19937_64 rng(41);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  ConverterOutput out;
  for (int trial = 0; trial < 5000; ++trial) {
    JointVectord tau(3), q(3), qd(3);
    for (int i = 0; i < 3; ++i) {
      q[i] = uniform(-1.5, 1.5);
      qd[i] = uniform(-3.0, 3.0);
      // Requested torque inside the unsaturated band.
      const double b = p.joints[i].band_rad * p.joints[i].stiffness_nm_per_rad;
      tau[i] = uniform(-0.9, 0.9) * b - p.joints[i].damping_nm_s_per_rad * qd[i] * 0.0;
    }
    convert_torque(p, tau, q, qd, JointVectord::Zero(3), out);
    for (int i = 0; i < 3; ++i) {
      if (out.saturated[i]) continue;  // B_e q̇ pushed it out of the band
      const plant::ServoModel& s = robot.servos[i].servo;
      // The firmware: whole-tick goal and encoder, P gain, PWM clamp; then eq. (3).
      plant::FirmwareState<double> fw;
      const double present = std::round(q[i] / s.rad_per_tick()) * s.rad_per_tick();
      const double duty = plant::firmware_duty(s, fw, out.goal_rad[i], present, true);
      const double produced = plant::motor_torque_nm(s.motor, duty, s.supply_voltage_v, qd[i]);
      const double one_tick = p.joints[i].stiffness_nm_per_rad * s.rad_per_tick();
      EXPECT_LE(std::abs(produced - tau[i]), one_tick + 1e-12)
          << "trial " << trial << " joint " << i;
      EXPECT_NEAR(out.achieved_torque_nm[i], tau[i], 0.5 * one_tick + 1e-12);
    }
  }
}

TEST(Converter, ClampsToTheBandAndTheLimitsRoundsToTicksAndFlags) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const ConverterParams p = make_converter(robot, ConverterKind::kStatic, 0.0);
  const ConverterJoint& j = p.joints[1];
  JointVectord tau(3), q(3), qd = JointVectord::Zero(3);
  tau << 0.0, 100.0, 0.0;  // far beyond the band
  q << 0.0, 0.5, 0.0;
  ConverterOutput out;
  convert_torque(p, tau, q, qd, JointVectord::Zero(3), out);
  EXPECT_TRUE(out.saturated[1]);
  EXPECT_FALSE(out.saturated[0]);
  EXPECT_NEAR(out.goal_rad[1] - q[1], j.band_rad, j.rad_per_tick);
  const double ticks = out.goal_rad[1] / j.rad_per_tick;
  EXPECT_NEAR(ticks, std::round(ticks), 1e-9);
  // Near the upper limit the goal stops at the limit.
  q << 0.0, j.upper_rad - 0.01, 0.0;
  convert_torque(p, tau, q, qd, JointVectord::Zero(3), out);
  EXPECT_TRUE(out.at_limit[1]);
  EXPECT_LE(out.goal_rad[1], j.upper_rad);
  // Non-finite inputs: hold the measured position.
  tau << NAN, 0.0, 0.0;
  q << 0.3, 0.0, 0.0;
  convert_torque(p, tau, q, qd, JointVectord::Zero(3), out);
  EXPECT_EQ(out.goal_rad[0], 0.3);
  EXPECT_TRUE(out.saturated[0]);
}

// Open-loop torque tracking on the plant: every control period the converter turns a desired
// torque profile into goals from the (delayed, quantised) measurement; returns the RMS
// difference between the motor torque the servos produce and the desired torque.
double torque_tracking_rms(ConverterKind kind, double latency_s) {
  plant::PlantOptions o;
  o.bus_latency_s = latency_s;
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const plant::PlantModel model(robot, o);
  plant::Plant sim(model);
  const double period = 0.002;
  const ConverterParams p = make_converter(robot, kind, latency_s + 0.5 * period);
  const plant::ArmModel arm = robot.arm_with_payload();
  ConverterOutput out;
  JointVectord previous_velocity = sim.measurement().velocity_rad_s;
  JointVectord accel = JointVectord::Zero(3);
  double sum = 0.0;
  long count = 0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * period;
    sim.advance_to(t);
    const plant::Measurement& m = sim.measurement();
    // Gravity compensation plus a 1.5 Hz torque wave that swings the arm.
    JointVectord tau = plant::gravity_torque<double>(arm, m.position_rad);
    for (int i = 0; i < 3; ++i) tau[i] += 0.4 * std::sin(2 * std::numbers::pi * 1.5 * t + i);
    // The acceleration the dynamic converter extrapolates with: filtered velocity differences.
    accel += 0.3 * ((m.velocity_rad_s - previous_velocity) / period - accel);
    previous_velocity = m.velocity_rad_s;
    convert_torque(p, tau, m.position_rad, m.velocity_rad_s, accel, out);
    sim.set_goal_positions(out.goal_rad);
    // Compare over the next period, at every firmware tick.
    for (int sub = 1; sub <= 2; ++sub) {
      sim.advance_to(t + sub * 0.001);
      if (k > 100) {
        sum += (sim.motor_torque_nm() - tau).squaredNorm();
        count += 3;
      }
    }
  }
  return std::sqrt(sum / static_cast<double>(count));
}

TEST(DynamicConverter, TracksTorqueBetterThanTheStaticOneUnderBusLatency) {
  const double static_rms = torque_tracking_rms(ConverterKind::kStatic, 0.002);
  const double dynamic_rms = torque_tracking_rms(ConverterKind::kDynamic, 0.002);
  const double static_no_latency = torque_tracking_rms(ConverterKind::kStatic, 0.0);
  std::printf(
      "[ info ] torque tracking RMS on cool3, 2 ms latency: static %.4f N·m, dynamic %.4f "
      "N·m (%.0f%% lower); static without latency %.4f N·m\n",
      static_rms, dynamic_rms, 100.0 * (1.0 - dynamic_rms / static_rms), static_no_latency);
  EXPECT_LT(dynamic_rms, static_rms);
}

TEST(Converter, ParamsAreValidated) {
  ConverterParams p = make_converter(plant::load_robot("cool3"), ConverterKind::kDynamic, 0.003);
  p.joints[2].stiffness_nm_per_rad = -1.0;
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("joints[2].stiffness_nm_per_rad"), std::string::npos);
  }
}

}  // namespace
}  // namespace smc::control

namespace smc::control {
namespace {

// The URDF effort limit bounds the torque the converter turns into a goal (and is flagged).
TEST(Converter, ClampsTheDesiredTorqueToTheEffortLimit) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  const ConverterParams p = make_converter(robot, ConverterKind::kStatic, 0.0);
  const int n = robot.arm.dof();
  ASSERT_DOUBLE_EQ(p.joints[1].effort_limit_nm, 4.1);  // cool3.urdf
  const JointVectord zero = JointVectord::Zero(n);
  ConverterOutput at_limit, beyond;
  convert_torque(p, JointVectord::Constant(n, 4.1), zero, zero, zero, at_limit);
  convert_torque(p, JointVectord::Constant(n, 40.0), zero, zero, zero, beyond);
  EXPECT_EQ(beyond.goal_rad[1], at_limit.goal_rad[1]);
  EXPECT_TRUE(beyond.saturated[1]);
  convert_torque(p, JointVectord::Constant(n, -40.0), zero, zero, zero, beyond);
  EXPECT_LE(beyond.achieved_torque_nm[1], 0.0);
  EXPECT_GE(beyond.achieved_torque_nm[1],
            -4.1 - p.joints[1].stiffness_nm_per_rad * p.joints[1].rad_per_tick);
}

}  // namespace
}  // namespace smc::control
