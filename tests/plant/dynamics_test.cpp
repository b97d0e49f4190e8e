// Rigid-body dynamics against independent truth: closed-form pendulum and double pendulum,
// gravity as the gradient of the potential energy, the skew-symmetry (passivity) property,
// and automatic derivatives with ceres::Jet.
#include "smc/plant/dynamics.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "smc/plant/robot_description.h"
#include "test_util.h"

namespace smc::plant {
namespace {

constexpr double kG = 9.81;

ArmJoint link_about_y(double mass, double com_z, double iyy, int parent, double offset_z) {
  ArmJoint j;
  j.parent = parent;
  j.axis = Eigen::Vector3d::UnitY();
  j.origin_translation_m = Eigen::Vector3d(0, 0, offset_z);
  j.link.mass_kg = mass;
  j.link.com_m = Eigen::Vector3d(0, 0, com_z);
  j.link.inertia_kg_m2 = Eigen::Vector3d(iyy, iyy, 1e-5).asDiagonal();
  return j;
}

TEST(Dynamics, SinglePendulumMatchesClosedForm) {
  ArmModel arm;
  arm.joints.push_back(link_about_y(0.49, -0.1, 2e-5, -1, 0.0));
  arm.joints[0].armature_kg_m2 = 0.0025;
  const double inertia = 0.49 * 0.01 + 2e-5 + 0.0025;
  for (double q : {-2.0, -0.3, 0.0, 0.7, 3.0}) {
    for (double qdd : {-5.0, 0.0, 2.5}) {
      JointVectord vq(1), vqd(1), vqdd(1);
      vq << q;
      vqd << 1.3;
      vqdd << qdd;
      const double expected = inertia * qdd + 0.49 * kG * 0.1 * std::sin(q);
      EXPECT_NEAR(inverse_dynamics<double>(arm, vq, vqd, vqdd)[0], expected, 1e-12);
    }
  }
}

TEST(Dynamics, DoublePendulumMatchesClosedForm) {
  const double m1 = 0.3, m2 = 0.25, l1 = 0.2, c1 = 0.1, c2 = 0.08, i1 = 9e-4, i2 = 7e-4;
  ArmModel arm;
  arm.joints.push_back(link_about_y(m1, -c1, i1, -1, 0.0));
  arm.joints.push_back(link_about_y(m2, -c2, i2, 0, -l1));
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVectord q = test::random_vector(2, rng, 3.0);
    const JointVectord qd = test::random_vector(2, rng, 4.0);
    const JointVectord qdd = test::random_vector(2, rng, 10.0);
    const double cq2 = std::cos(q[1]), sq2 = std::sin(q[1]);
    Eigen::Matrix2d m;
    m(0, 0) = m1 * c1 * c1 + i1 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * cq2) + i2;
    m(0, 1) = m(1, 0) = m2 * (c2 * c2 + l1 * c2 * cq2) + i2;
    m(1, 1) = m2 * c2 * c2 + i2;
    const double h = m2 * l1 * c2 * sq2;
    const Eigen::Vector2d coriolis(-h * (2 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0]);
    const Eigen::Vector2d gravity(
        kG * (m1 * c1 + m2 * l1) * std::sin(q[0]) + m2 * kG * c2 * std::sin(q[0] + q[1]),
        m2 * kG * c2 * std::sin(q[0] + q[1]));
    const Eigen::Vector2d expected = m * qdd.head<2>() + coriolis + gravity;
    const JointVectord tau = inverse_dynamics<double>(arm, q, qd, qdd);
    EXPECT_NEAR(tau[0], expected[0], 1e-12);
    EXPECT_NEAR(tau[1], expected[1], 1e-12);
    const JointMatrixd mm = mass_matrix<double>(arm, q);
    EXPECT_NEAR((mm - m).norm(), 0.0, 1e-13);
  }
}

class PresetDynamics : public ::testing::TestWithParam<const char*> {};

TEST_P(PresetDynamics, GravityIsTheGradientOfPotentialEnergy) {
  const ArmModel arm = load_robot(GetParam()).arm_with_payload();
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    JointVectord q, qd;
    test::random_state(arm, rng, 0.0, q, qd);
    const JointVectord g = gravity_torque<double>(arm, q);
    for (int i = 0; i < arm.dof(); ++i) {
      const double h = 1e-6;
      JointVectord qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const double fd = (potential_energy_j(arm, qp) - potential_energy_j(arm, qm)) / (2 * h);
      EXPECT_NEAR(g[i], fd, 1e-7 * std::max(1.0, std::abs(fd))) << "joint " << i;
    }
  }
}

TEST_P(PresetDynamics, CoriolisSatisfiesPassivity) {
  // q̇ᵀ (Ṁ − 2C) q̇ = 0, i.e. q̇ᵀ C q̇ = ½ q̇ᵀ Ṁ q̇ with Ṁ by central differences along q̇.
  const ArmModel arm = load_robot(GetParam()).arm_with_payload();
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    JointVectord q, qd;
    test::random_state(arm, rng, 3.0, q, qd);
    const double h = 1e-6;
    const JointMatrixd mdot =
        (mass_matrix<double>(arm, q + h * qd) - mass_matrix<double>(arm, q - h * qd)) / (2 * h);
    const double lhs = qd.dot(coriolis_torque<double>(arm, q, qd));
    const double rhs = 0.5 * qd.dot(mdot * qd);
    EXPECT_NEAR(lhs, rhs, 1e-6 * std::max(1.0, std::abs(rhs)));
  }
}

TEST_P(PresetDynamics, MassMatrixIsSymmetricPositiveDefinite) {
  const ArmModel arm = load_robot(GetParam()).arm_with_payload();
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 50; ++trial) {
    JointVectord q, qd;
    test::random_state(arm, rng, 0.0, q, qd);
    const JointMatrixd m = mass_matrix<double>(arm, q);
    EXPECT_NEAR((m - m.transpose()).norm(), 0.0, 1e-15);
    EXPECT_EQ(m.llt().info(), Eigen::Success);
    // Forward and inverse dynamics are inverses of each other.
    const JointVectord tau = test::random_vector(arm.dof(), rng, 2.0);
    const JointVectord qdd = forward_dynamics<double>(arm, q, qd, tau);
    EXPECT_LT((inverse_dynamics<double>(arm, q, qd, qdd) - tau).norm(), 1e-10);
  }
}

TEST_P(PresetDynamics, JetDerivativeOfTorqueByAccelerationIsTheMassMatrix) {
  using Jet = ceres::Jet<double, kMaxJoints>;
  const ArmModel arm = load_robot(GetParam()).arm_with_payload();
  const int n = arm.dof();
  std::mt19937_64 rng(19);
  JointVectord q, qd;
  test::random_state(arm, rng, 2.0, q, qd);
  JointVector<Jet> jq(n), jqd(n), jqdd(n);
  for (int i = 0; i < n; ++i) {
    jq[i] = Jet(q[i]);
    jqd[i] = Jet(qd[i]);
    jqdd[i] = Jet(0.0, i);  // seed ∂/∂q̈_i
  }
  const JointVector<Jet> tau = inverse_dynamics<Jet>(arm, jq, jqd, jqdd);
  const JointMatrixd m = mass_matrix<double>(arm, q);
  const JointVectord bias = bias_torque<double>(arm, q, qd);
  for (int r = 0; r < n; ++r) {
    EXPECT_NEAR(tau[r].a, bias[r], 1e-12);
    for (int c = 0; c < n; ++c) EXPECT_NEAR(tau[r].v[c], m(r, c), 1e-12);
  }
}

// The composite-rigid-body mass matrix against its definition, the columns of RNEA (τ for a
// unit q̈ without velocity or gravity), with armatures and a payload as InertialParams, on
// every preset and on a branched tree with tilted axes and rotated, offset joints.
TEST_P(PresetDynamics, CompositeRigidBodyMassMatrixIsTheColumnsOfRnea) {
  const ArmModel arm = load_robot(GetParam()).arm;
  const int n = arm.dof();
  InertialParams<double> params;
  params.armature_kg_m2 = JointVectord(n);
  for (int i = 0; i < n; ++i) params.armature_kg_m2[i] = 0.002 * (i + 1);
  params.payload_joint = n - 1;
  params.payload_mass_kg = 0.27;
  params.payload_com_m = Eigen::Vector3d(0.03, -0.02, 0.06);
  params.payload_inertia_kg_m2 << 3e-4, 1e-5, -2e-5, 1e-5, 2e-4, 3e-5, -2e-5, 3e-5, 1e-4;
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < 20; ++trial) {
    JointVectord q, qd;
    test::random_state(arm, rng, 0.0, q, qd);
    const JointMatrixd want = detail::mass_matrix_by_columns<double>(arm, q);
    EXPECT_LT((mass_matrix<double>(arm, q) - want).norm(), 1e-13 * (1.0 + want.norm()));
    const JointMatrixd want_p = detail::mass_matrix_by_columns<double>(arm, q, &params);
    EXPECT_LT((mass_matrix<double>(arm, q, &params) - want_p).norm(),
              1e-13 * (1.0 + want_p.norm()));
  }
}

TEST(Dynamics, CompositeRigidBodyMassMatrixOnABranchedTree) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ArmModel arm;
  for (int parent : {-1, 0, 0, 1, 2, 2}) {  // link 0 carries two branches
    ArmJoint j;
    j.parent = parent;
    j.axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    j.origin_rotation =
        Eigen::AngleAxisd(u(rng) * 3.0, Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
    j.origin_translation_m = 0.2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    j.link.mass_kg = 0.5 + 0.4 * u(rng);
    j.link.com_m = 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d a = 0.01 * Eigen::Matrix3d::Random();
    j.link.inertia_kg_m2 = a * a.transpose() + 1e-4 * Eigen::Matrix3d::Identity();
    j.armature_kg_m2 = 0.001 * (1.0 + u(rng));
    arm.joints.push_back(j);
  }
  for (int trial = 0; trial < 20; ++trial) {
    JointVectord q(arm.dof());
    for (int i = 0; i < arm.dof(); ++i) q[i] = 3.0 * u(rng);
    const JointMatrixd want = detail::mass_matrix_by_columns<double>(arm, q);
    const JointMatrixd got = mass_matrix<double>(arm, q);
    EXPECT_LT((got - want).norm(), 1e-13 * (1.0 + want.norm()));
    EXPECT_EQ(got(3, 2), 0.0);  // joints on different branches do not couple
    EXPECT_EQ(got(1, 4), 0.0);
  }
}

// InertialParams (the armatures and a payload as parameters of the dynamics, for the
// whole-arm identification) give the same torques as the model with those values built in
// (with_payload and ArmJoint::armature_kg_m2), and Jets carry their derivatives: checked
// against central differences.
TEST_P(PresetDynamics, InertialParamsMatchTheModelWithThemBuiltIn) {
  const RobotDescription robot = load_robot(GetParam());
  const ArmModel arm = robot.arm;
  const int n = arm.dof();
  const int k = n - 1;  // the payload on the last link
  RigidInertia payload;
  payload.mass_kg = 0.31;
  payload.com_m = Eigen::Vector3d(0.02, -0.01, 0.05);
  payload.inertia_kg_m2 = Eigen::Vector3d(2e-4, 3e-4, 1e-4).asDiagonal();
  ArmModel built = with_payload(arm, k, payload);
  InertialParams<double> params;
  params.armature_kg_m2 = JointVectord(n);
  for (int i = 0; i < n; ++i) {
    params.armature_kg_m2[i] = 0.001 * (i + 1);
    built.joints[i].armature_kg_m2 = params.armature_kg_m2[i];
  }
  params.payload_joint = k;
  params.payload_mass_kg = payload.mass_kg;
  params.payload_com_m = payload.com_m;
  params.payload_inertia_kg_m2 = payload.inertia_kg_m2;
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 5; ++trial) {
    JointVectord q, qd, qdd(n);
    test::random_state(arm, rng, 2.0, q, qd);
    for (int i = 0; i < n; ++i) qdd[i] = std::uniform_real_distribution<double>(-3.0, 3.0)(rng);
    const JointVectord expected = inverse_dynamics<double>(built, q, qd, qdd);
    const JointVectord got = detail::rnea<double>(arm, q, qd, qdd, arm.gravity_m_s2, &params);
    EXPECT_LT((got - expected).norm(), 1e-12 * (1.0 + expected.norm()));
    EXPECT_LT((mass_matrix<double>(arm, q, &params) - mass_matrix<double>(built, q)).norm(), 1e-12);
    // ∂τ/∂(payload mass, com x, armature of joint 0) by Jets against central differences.
    using Jet = ceres::Jet<double, 3>;
    InertialParams<Jet> jp;
    jp.armature_kg_m2 = params.armature_kg_m2.cast<Jet>();
    jp.armature_kg_m2[0].v[2] = 1.0;
    jp.payload_joint = k;
    jp.payload_mass_kg = Jet(payload.mass_kg, 0);
    jp.payload_com_m = payload.com_m.cast<Jet>();
    jp.payload_com_m.x().v[1] = 1.0;
    jp.payload_inertia_kg_m2 = payload.inertia_kg_m2.cast<Jet>();
    const JointVector<Jet> tj = detail::rnea<Jet>(
        arm, q.cast<Jet>(), qd.cast<Jet>(), qdd.cast<Jet>(), arm.gravity_m_s2.cast<Jet>(), &jp);
    const double h = 1e-6;
    for (int d = 0; d < 3; ++d) {
      InertialParams<double> up = params, down = params;
      if (d == 0) {
        up.payload_mass_kg += h;
        down.payload_mass_kg -= h;
      } else if (d == 1) {
        up.payload_com_m.x() += h;
        down.payload_com_m.x() -= h;
      } else {
        up.armature_kg_m2[0] += h;
        down.armature_kg_m2[0] -= h;
      }
      const JointVectord fd = (detail::rnea<double>(arm, q, qd, qdd, arm.gravity_m_s2, &up) -
                               detail::rnea<double>(arm, q, qd, qdd, arm.gravity_m_s2, &down)) /
                              (2 * h);
      for (int r = 0; r < n; ++r) EXPECT_NEAR(tj[r].v[d], fd[r], 1e-6 * (1.0 + std::abs(fd[r])));
    }
  }
}

// The joints gravity_free_joints lists carry no gravity torque at any pose (RNEA, with the
// payload), and every other joint carries some at one of 50 random poses.
TEST_P(PresetDynamics, GravityFreeJointsCarryNoGravityTorqueAtAnyPose) {
  RobotDescription robot = load_robot(GetParam());
  // A payload off every axis: a joint not listed then carries its weight at some pose (arm6's
  // nominal payload sits on the last wrist roll's axis, which then carries none either).
  if (robot.payload) robot.payload->inertia.com_m += Eigen::Vector3d(0.013, 0.007, 0.0);
  const ArmModel arm = robot.arm_with_payload();
  const std::vector<int> free = gravity_free_joints(arm);
  std::vector<double> largest(static_cast<size_t>(arm.dof()), 0.0);
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    JointVectord q, qd;
    test::random_state(arm, rng, 0.0, q, qd);
    const JointVectord g = gravity_torque<double>(arm, q);
    for (int i = 0; i < arm.dof(); ++i)
      largest[static_cast<size_t>(i)] = std::max(largest[static_cast<size_t>(i)], std::abs(g[i]));
  }
  for (int i = 0; i < arm.dof(); ++i) {
    const bool listed = std::find(free.begin(), free.end(), i) != free.end();
    if (listed) {
      EXPECT_LT(largest[static_cast<size_t>(i)], 1e-12) << arm.joints[static_cast<size_t>(i)].name;
    } else {
      EXPECT_GT(largest[static_cast<size_t>(i)], 1e-3) << arm.joints[static_cast<size_t>(i)].name;
    }
  }
  const std::string name = GetParam();
  if (name == "cool3" || name == "arm6") {
    EXPECT_EQ(free, std::vector<int>{0});
  }
}

// A vertical joint is gravity-free only below gravity-free joints: two yaws in a row are, a
// yaw vertical at q = 0 below a pitch is not (the pitch tilts it), nor is a tilted yaw.
TEST(Dynamics, GravityFreeJointsNeedEveryJointAboveVertical) {
  ArmModel arm;
  for (int i = 0; i < 4; ++i) {
    ArmJoint j = link_about_y(0.1, 0.05, 1e-4, i - 1, 0.1);
    j.link.com_m = Eigen::Vector3d(0.02, 0.01, 0.05);
    arm.joints.push_back(j);
  }
  arm.joints[0].axis = Eigen::Vector3d::UnitZ();
  arm.joints[1].axis = Eigen::Vector3d::UnitZ();
  arm.joints[2].axis = Eigen::Vector3d::UnitY();
  arm.joints[3].axis = Eigen::Vector3d::UnitZ();
  EXPECT_EQ(gravity_free_joints(arm), (std::vector<int>{0, 1}));
  // The second yaw's frame turned 90 degrees about x: its axis is horizontal.
  arm.joints[1].origin_rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).matrix();
  EXPECT_EQ(gravity_free_joints(arm), (std::vector<int>{0}));
  // Its axis along y in that frame is along z in the base's: vertical again, and so is the
  // pitch's below it, now turned with it.
  arm.joints[1].axis = Eigen::Vector3d::UnitY();
  EXPECT_EQ(gravity_free_joints(arm), (std::vector<int>{0, 1, 2}));
  arm.gravity_m_s2 = Eigen::Vector3d::Zero();
  EXPECT_EQ(gravity_free_joints(arm), (std::vector<int>{0, 1, 2, 3}));
}

INSTANTIATE_TEST_SUITE_P(Presets, PresetDynamics,
                         ::testing::Values("pendulum1", "planar2", "cool3", "arm6"));

}  // namespace
}  // namespace smc::plant
