#include "smc/plant/arm_model.h"

#include <Eigen/Geometry>
#include <stdexcept>

namespace smc::plant {

RigidInertia combine(const RigidInertia& a, const RigidInertia& b) {
  RigidInertia out;
  out.mass_kg = a.mass_kg + b.mass_kg;
  if (out.mass_kg <= 0.0) {
    out.inertia_kg_m2 = a.inertia_kg_m2 + b.inertia_kg_m2;
    return out;
  }
  out.com_m = (a.mass_kg * a.com_m + b.mass_kg * b.com_m) / out.mass_kg;
  auto shifted = [&](const RigidInertia& body) {
    const Eigen::Vector3d d = body.com_m - out.com_m;
    return Eigen::Matrix3d(body.inertia_kg_m2 +
                           body.mass_kg *
                               (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  out.inertia_kg_m2 = shifted(a) + shifted(b);
  return out;
}

RigidInertia transform(const RigidInertia& body, const Eigen::Matrix3d& rotation_a_b,
                       const Eigen::Vector3d& translation_a_b_m) {
  RigidInertia out;
  out.mass_kg = body.mass_kg;
  out.com_m = rotation_a_b * body.com_m + translation_a_b_m;
  out.inertia_kg_m2 = rotation_a_b * body.inertia_kg_m2 * rotation_a_b.transpose();
  return out;
}

int ArmModel::joint_index(const std::string& joint_name) const {
  for (int i = 0; i < dof(); ++i) {
    if (joints[i].name == joint_name) return i;
  }
  return -1;
}

int ArmModel::link_index(const std::string& link_name) const {
  for (int i = 0; i < dof(); ++i) {
    if (joints[i].child_link == link_name) return i;
  }
  return -2;
}

std::vector<int> gravity_free_joints(const ArmModel& model) {
  std::vector<int> free;
  const double g = model.gravity_m_s2.norm();
  if (!(g > 0.0)) {  // no gravity: none is loaded
    for (int i = 0; i < model.dof(); ++i) free.push_back(i);
    return free;
  }
  const Eigen::Vector3d down = model.gravity_m_s2 / g;
  std::vector<Eigen::Matrix3d> rotation(model.joints.size());  // base-from-joint frame at q = 0
  std::vector<bool> is_free(model.joints.size(), false);
  for (size_t i = 0; i < model.joints.size(); ++i) {
    const ArmJoint& j = model.joints[i];
    const bool above_free = j.parent < 0 || is_free[static_cast<size_t>(j.parent)];
    rotation[i] =
        (j.parent < 0 ? Eigen::Matrix3d::Identity() : rotation[static_cast<size_t>(j.parent)]) *
        j.origin_rotation;
    // Joints above it that turn about the vertical keep a vertical axis vertical.
    const Eigen::Vector3d axis = rotation[i] * j.axis.normalized();
    is_free[i] = above_free && axis.cross(down).norm() < 1e-9;
    if (is_free[i]) free.push_back(static_cast<int>(i));
  }
  return free;
}

ArmModel with_payload(const ArmModel& model, int joint_index, const RigidInertia& payload) {
  if (joint_index < 0 || joint_index >= model.dof()) {
    throw std::out_of_range("with_payload: joint index out of range");
  }
  ArmModel out = model;
  out.joints[joint_index].link = combine(out.joints[joint_index].link, payload);
  return out;
}

}  // namespace smc::plant
