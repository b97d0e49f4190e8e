// Kinematic tree and inertias of a fixed-base arm with revolute joints (the "Model" of the
// plant: immutable, shared by every simulation and controller).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace smc::plant {

// Mass properties of a rigid body in a link frame.
struct RigidInertia {
  double mass_kg = 0.0;
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();          // centre of mass, link frame
  Eigen::Matrix3d inertia_kg_m2 = Eigen::Matrix3d::Zero();  // about the COM, link axes
};

// Combines two bodies expressed in the same frame (parallel-axis theorem).
RigidInertia combine(const RigidInertia& a, const RigidInertia& b);

// Expresses a body given in frame B in frame A, where (R, p) is the pose of B in A.
RigidInertia transform(const RigidInertia& body, const Eigen::Matrix3d& rotation_a_b,
                       const Eigen::Vector3d& translation_a_b_m);

// One revolute joint and the link it moves (the joint frame is the child link's frame).
struct ArmJoint {
  std::string name;        // URDF joint name
  std::string child_link;  // URDF link moved by this joint
  int parent = -1;         // index of the joint that moves the parent link; -1 for the base
  Eigen::Matrix3d origin_rotation = Eigen::Matrix3d::Identity();   // child axes in parent, q=0
  Eigen::Vector3d origin_translation_m = Eigen::Vector3d::Zero();  // child origin in parent
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();              // unit rotation axis, child frame
  double lower_rad = -std::numeric_limits<double>::infinity();  // position limits
  double upper_rad = std::numeric_limits<double>::infinity();
  // URDF `<limit effort>`: the converter clamps desired torques to it [N·m]. (URDF `velocity`
  // is not read: the servo model's no-load speed and the measurement guard bound velocities.)
  double effort_limit_nm = std::numeric_limits<double>::infinity();
  RigidInertia link;            // child link, with the links fixed to it merged in
  double armature_kg_m2 = 0.0;  // J_a, reflected rotor inertia of the joint's servo

  // Inertia about the COM used by the dynamics: the link's plus the armature modelled as a
  // massless rotor on the joint axis, J_a·a·aᵀ (docs/plant.md explains the choice). Bullet
  // and the Eigen dynamics use exactly this, so they can be compared to rounding error.
  Eigen::Matrix3d effective_inertia_kg_m2() const {
    return link.inertia_kg_m2 + armature_kg_m2 * axis * axis.transpose();
  }
};

struct ArmModel {
  std::string name;
  std::vector<ArmJoint> joints;                   // topological order: joints[i].parent < i
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -9.81};  // in the base frame
  // What the URDF says that the toolkit reads but does not simulate ("FILE:LINE: what"):
  // <dynamics>, <safety_controller>, <calibration>, <transmission>, <gazebo>. The commands
  // print them as notes.
  std::vector<std::string> notes;

  int dof() const { return static_cast<int>(joints.size()); }
  // Index of the joint with this name, or -1.
  int joint_index(const std::string& joint_name) const;
  // Index of the joint that moves this link, -1 for the base, -2 when unknown.
  int link_index(const std::string& link_name) const;
};

// The joints whose axis stays parallel to gravity at every configuration (a base yaw, and a
// vertical joint below only such joints): gravity exerts no torque about them whatever the
// arm's pose or payload, so they can coast with their torque off without the arm falling.
// Each is vertical at q = 0 (within 1e-9 rad) and every joint above it is one of them (all
// joints without gravity).
std::vector<int> gravity_free_joints(const ArmModel& model);

// Returns a copy of `model` with `payload` (given in the frame of link `joint_index`'s child
// link) rigidly attached to that link.
ArmModel with_payload(const ArmModel& model, int joint_index, const RigidInertia& payload);

}  // namespace smc::plant
