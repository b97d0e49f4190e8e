// Rigid-body dynamics of an ArmModel in Eigen, templated on the scalar type (double, or
// ceres::Jet for automatic derivatives): SPEC eq. (1) without friction,
//   M(q) q̈ + C(q, q̇) q̇ + G(q) = τ.
// Recursive Newton–Euler (RNEA) in link frames; the mass matrix by columns of RNEA. The
// armature enters through ArmJoint::effective_inertia_kg_m2(). No heap allocation.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <array>
#include <cassert>
#include <cmath>

#include "smc/plant/arm_model.h"
#include "smc/plant/types.h"

namespace smc::plant {

namespace detail {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// Rotation of angle q about unit axis a (Rodrigues).
template <typename T>
Mat3<T> axis_rotation(const Eigen::Vector3d& axis, const T& q) {
  using std::cos;
  using std::sin;
  const T c = cos(q), s = sin(q), v = T(1.0) - c;
  const T x = T(axis.x()), y = T(axis.y()), z = T(axis.z());
  Mat3<T> r;
  r << c + x * x * v, x * y * v - z * s, x * z * v + y * s,  //
      y * x * v + z * s, c + y * y * v, y * z * v - x * s,   //
      z * x * v - y * s, z * y * v + x * s, c + z * z * v;
  return r;
}

}  // namespace detail

// Inertial parameters that replace or add to an ArmModel's, in the scalar of the dynamics (so
// that an identification differentiates through them): every joint's armature (replacing
// ArmJoint::armature_kg_m2) and a payload rigidly attached to one link (what
// with_payload(model, payload_joint, ...) adds, in that link's frame).
template <typename T>
struct InertialParams {
  JointVector<T> armature_kg_m2;  // (n)
  int payload_joint = -1;         // -1: no payload
  T payload_mass_kg = T(0.0);
  Eigen::Matrix<T, 3, 1> payload_com_m = Eigen::Matrix<T, 3, 1>::Zero();          // link frame
  Eigen::Matrix<T, 3, 3> payload_inertia_kg_m2 = Eigen::Matrix<T, 3, 3>::Zero();  // about its COM
};

namespace detail {

// RNEA with an explicit gravity vector (zero gravity gives M q̈ + C q̇); `params` (may be null)
// replaces the armatures and adds the payload.
template <typename T>
JointVector<T> rnea(const ArmModel& model, const JointVector<T>& q, const JointVector<T>& qd,
                    const JointVector<T>& qdd, const Vec3<T>& gravity,
                    const InertialParams<T>* params = nullptr) {
  const int n = model.dof();
  assert(q.size() == n && qd.size() == n && qdd.size() == n);
  std::array<Mat3<T>, kMaxJoints> rot;  // parent-from-child rotation
  std::array<Vec3<T>, kMaxJoints> w, dw, dv, f, nn;
  for (int i = 0; i < n; ++i) {
    const ArmJoint& j = model.joints[i];
    const int p = j.parent;
    rot[i] = j.origin_rotation.cast<T>() * axis_rotation(j.axis, q[i]);
    const Mat3<T> rt = rot[i].transpose();
    const Vec3<T> a = j.axis.cast<T>();
    const Vec3<T> pt = j.origin_translation_m.cast<T>();
    const Vec3<T> w_p = p < 0 ? Vec3<T>::Zero() : w[p];
    const Vec3<T> dw_p = p < 0 ? Vec3<T>::Zero() : dw[p];
    const Vec3<T> dv_p = p < 0 ? Vec3<T>(-gravity) : dv[p];
    const Vec3<T> w_in = rt * w_p;
    w[i] = w_in + a * qd[i];
    dw[i] = rt * dw_p + w_in.cross(a * qd[i]) + a * qdd[i];
    dv[i] = rt * (dv_p + dw_p.cross(pt) + w_p.cross(w_p.cross(pt)));
    const Vec3<T> c = j.link.com_m.cast<T>();
    const Vec3<T> dvc = dv[i] + dw[i].cross(c) + w[i].cross(w[i].cross(c));
    const Mat3<T> inertia = params ? Mat3<T>(j.link.inertia_kg_m2.cast<T>() +
                                             params->armature_kg_m2[i] * a * a.transpose())
                                   : Mat3<T>(j.effective_inertia_kg_m2().cast<T>());
    f[i] = T(j.link.mass_kg) * dvc;
    nn[i] = inertia * dw[i] + w[i].cross(inertia * w[i]) + c.cross(f[i]);
    if (params && i == params->payload_joint) {
      const Vec3<T>& cp = params->payload_com_m;
      const Mat3<T>& ip = params->payload_inertia_kg_m2;
      const Vec3<T> fp =
          params->payload_mass_kg * (dv[i] + dw[i].cross(cp) + w[i].cross(w[i].cross(cp)));
      f[i] += fp;
      nn[i] += ip * dw[i] + w[i].cross(ip * w[i]) + cp.cross(fp);
    }
  }
  JointVector<T> tau(n);
  for (int i = n - 1; i >= 0; --i) {
    const ArmJoint& j = model.joints[i];
    tau[i] = nn[i].dot(j.axis.cast<T>());
    const int p = j.parent;
    if (p >= 0) {
      const Vec3<T> fp = rot[i] * f[i];
      f[p] += fp;
      nn[p] += rot[i] * nn[i] + j.origin_translation_m.cast<T>().cross(fp);
    }
  }
  return tau;
}

}  // namespace detail

// Inverse dynamics: τ = M(q) q̈ + C(q, q̇) q̇ + G(q)  [N·m] (n).
template <typename T>
JointVector<T> inverse_dynamics(const ArmModel& model, const JointVector<T>& q,
                                const JointVector<T>& qd, const JointVector<T>& qdd) {
  return detail::rnea<T>(model, q, qd, qdd, model.gravity_m_s2.cast<T>());
}

// Gravity torque G(q) [N·m] (n).
template <typename T>
JointVector<T> gravity_torque(const ArmModel& model, const JointVector<T>& q) {
  const JointVector<T> zero = JointVector<T>::Zero(q.size());
  return detail::rnea<T>(model, q, zero, zero, model.gravity_m_s2.cast<T>());
}

// Velocity-product torque C(q, q̇) q̇ [N·m] (n).
template <typename T>
JointVector<T> coriolis_torque(const ArmModel& model, const JointVector<T>& q,
                               const JointVector<T>& qd) {
  const JointVector<T> zero = JointVector<T>::Zero(q.size());
  return detail::rnea<T>(model, q, qd, zero, detail::Vec3<T>::Zero());
}

// Bias torque C(q, q̇) q̇ + G(q) [N·m] (n); `params` as in detail::rnea.
template <typename T>
JointVector<T> bias_torque(const ArmModel& model, const JointVector<T>& q, const JointVector<T>& qd,
                           const InertialParams<T>* params = nullptr) {
  const JointVector<T> zero = JointVector<T>::Zero(q.size());
  return detail::rnea<T>(model, q, qd, zero, model.gravity_m_s2.cast<T>(), params);
}

// Joint-space mass matrix M(q) [kg·m²] (n × n), symmetric positive definite; `params` as in
// detail::rnea.
template <typename T>
JointMatrix<T> mass_matrix(const ArmModel& model, const JointVector<T>& q,
                           const InertialParams<T>* params = nullptr) {
  const int n = model.dof();
  JointMatrix<T> m(n, n);
  const JointVector<T> zero = JointVector<T>::Zero(n);
  for (int c = 0; c < n; ++c) {
    JointVector<T> unit = JointVector<T>::Zero(n);
    unit[c] = T(1.0);
    m.col(c) = detail::rnea<T>(model, q, zero, unit, detail::Vec3<T>::Zero(), params);
  }
  // Symmetrise away rounding differences between the two triangles.
  const JointMatrix<T> sym = (m + m.transpose()) * T(0.5);
  return sym;
}

// Forward dynamics: q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q))  [rad/s²] (n).
template <typename T>
JointVector<T> forward_dynamics(const ArmModel& model, const JointVector<T>& q,
                                const JointVector<T>& qd, const JointVector<T>& tau) {
  const JointMatrix<T> m = mass_matrix<T>(model, q);
  const JointVector<T> rhs = tau - bias_torque<T>(model, q, qd);
  return m.llt().solve(rhs);
}

// Pose of every link frame in the base frame at configuration q.
struct LinkPoses {
  std::array<Eigen::Matrix3d, kMaxJoints> rotation;    // base-from-link
  std::array<Eigen::Vector3d, kMaxJoints> position_m;  // link origin in base
};
LinkPoses forward_kinematics(const ArmModel& model, const JointVectord& q);

// Kinetic energy ½ q̇ᵀ M(q) q̇ [J].
double kinetic_energy_j(const ArmModel& model, const JointVectord& q, const JointVectord& qd);
// Potential energy −Σ m_i gᵀ c_i [J] (zero at the base origin).
double potential_energy_j(const ArmModel& model, const JointVectord& q);

}  // namespace smc::plant
