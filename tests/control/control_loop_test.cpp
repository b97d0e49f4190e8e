// ControlLoop: the one step the simulation runner and the deployment runtime share. Checked
// against the parts it composes (the converter called by hand), and on its own rules: kinematic
// goals pass through clamped to the joint limits, a guard fault holds the last good position
// and sticks, a non-finite goal is caught.
#include "smc/control/control_loop.h"

#include <gtest/gtest.h>

#include <cmath>

namespace smc::control {
namespace {

struct Cool3 {
  plant::RobotDescription robot = plant::load_robot("cool3");
  int n = robot.arm.dof();
  plant::TrajectorySample ref{JointVectord::Zero(n), JointVectord::Zero(n), JointVectord::Zero(n)};
  LoopMeasurement m{0.0, JointVectord::Zero(n), JointVectord::Zero(n)};
  LoopCommand command;
};

TEST(ControlLoop, TorqueGoalsAreTheConvertersAndFeedTheTdeBack) {
  Cool3 s;
  auto controller = make_controller("tdc", s.robot, {}, 0.002);
  auto twin = make_controller("tdc", s.robot, {}, 0.002);
  const ConverterParams conv = make_converter(s.robot, ConverterKind::kDynamic, 0.003);
  ControlLoop loop(s.robot.arm, *controller, conv, 0.002);
  loop.reset(s.m.position_rad, s.m.velocity_rad_s);
  twin->reset(s.m.position_rad, s.m.velocity_rad_s);
  ControlInput in;
  in.previous_torque_nm = JointVectord::Zero(s.n);
  ControlOutput out;
  ConverterOutput by_hand;
  for (int k = 0; k < 200; ++k) {
    s.m.time_s = 0.002 * k;
    for (int j = 0; j < s.n; ++j) {
      s.ref.position_rad[j] = 0.2 * std::sin(0.05 * k + j);
      s.m.position_rad[j] = 0.9 * s.ref.position_rad[j];
      s.m.velocity_rad_s[j] = 0.1 * std::cos(0.05 * k);
    }
    in.time_s = s.m.time_s;
    in.q_d = s.ref.position_rad;
    in.qd_d = s.ref.velocity_rad_s;
    in.qdd_d = s.ref.acceleration_rad_s2;
    in.q = s.m.position_rad;
    in.qd = s.m.velocity_rad_s;
    ASSERT_EQ(loop.step(s.ref, s.m, s.command), LoopStatus::kOk);
    twin->step(in, out);
    convert_torque(conv, out.torque_nm, in.q, in.qd, out.expected_acceleration_rad_s2, by_hand);
    in.previous_torque_nm = by_hand.achieved_torque_nm;
    ASSERT_EQ(s.command.goal_rad, by_hand.goal_rad) << "period " << k;
    ASSERT_EQ(s.command.torque_desired_nm, out.torque_nm);
    ASSERT_EQ(s.command.torque_achieved_nm, by_hand.achieved_torque_nm);
  }
}

TEST(ControlLoop, KinematicGoalsAreClampedToTheJointLimits) {
  Cool3 s;
  auto controller = make_controller("kinematic", s.robot, {}, 0.002);
  ControlLoop loop(s.robot.arm, *controller, ConverterParams{}, 0.002);  // no converter needed
  loop.reset(s.m.position_rad, s.m.velocity_rad_s);
  s.ref.position_rad[1] = s.robot.arm.joints[1].upper_rad + 0.5;
  s.m.position_rad[1] = 0.0;
  EXPECT_EQ(loop.step(s.ref, s.m, s.command), LoopStatus::kOk);
  EXPECT_EQ(s.command.goal_rad[1], s.robot.arm.joints[1].upper_rad);
  EXPECT_TRUE(s.command.at_limit[1]);
  EXPECT_FALSE(s.command.at_limit[0]);
}

TEST(ControlLoop, AGuardFaultHoldsTheLastGoodPositionAndSticks) {
  Cool3 s;
  auto controller = make_controller("abnftsmc", s.robot, {}, 0.002);
  GuardOptions g;
  g.max_bad_cycles = 3;
  ControlLoop loop(s.robot.arm, *controller,
                   make_converter(s.robot, ConverterKind::kDynamic, 0.003), 0.002, g);
  s.m.position_rad[2] = 0.1;
  loop.reset(s.m.position_rad, s.m.velocity_rad_s);
  EXPECT_EQ(loop.step(s.ref, s.m, s.command), LoopStatus::kOk);
  LoopStatus status = LoopStatus::kOk;
  for (int k = 0; k < 3; ++k) {
    s.m.position_rad[2] = NAN;
    status = loop.step(s.ref, s.m, s.command);
    if (k < 2) {
      EXPECT_EQ(status, LoopStatus::kRepaired);
    }
  }
  EXPECT_EQ(status, LoopStatus::kFault);
  EXPECT_NEAR(s.command.goal_rad[2], 0.1, 1e-12);  // the prediction from the last good reading
  EXPECT_EQ(s.command.torque_desired_nm.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NE(loop.fault().find("3 readings in a row rejected (last: not finite)"), std::string::npos)
      << loop.fault();
  s.m.position_rad[2] = 0.1;  // a good reading does not clear a fault
  EXPECT_TRUE(is_stop(loop.step(s.ref, s.m, s.command)));
}

TEST(ControlLoop, RefusesAConverterOfAnotherArm) {
  Cool3 s;
  auto controller = make_controller("tdc", s.robot, {}, 0.002);
  ConverterParams conv = make_converter(s.robot, ConverterKind::kDynamic, 0.003);
  conv.joints.pop_back();
  EXPECT_THROW(ControlLoop(s.robot.arm, *controller, conv, 0.002), std::invalid_argument);
  EXPECT_THROW(ControlLoop(s.robot.arm, *controller,
                           make_converter(s.robot, ConverterKind::kDynamic, 0.003), 0.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace smc::control
