// Rigid-body dynamics of an ArmModel in Eigen, templated on the scalar type (double, or
// ceres::Jet for automatic derivatives): SPEC eq. (1) without friction,
//   M(q) q̈ + C(q, q̇) q̇ + G(q) = τ.
// Recursive Newton–Euler (RNEA) in link frames; the mass matrix by the composite-rigid-body
// algorithm (CRBA). The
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
// detail::rnea. By the composite-rigid-body algorithm: every link's inertia about its origin
// (mass m, first moment h = m c, rotational inertia Ī about the origin), the composites
// accumulated from the tip to the base, and M_ij = a_j · n_i(j), the moment about joint j's
// axis of the force that a unit acceleration of joint i needs from its subtree. One pass of
// about the cost of one RNEA instead of n (detail::mass_matrix_by_columns, the columns of
// RNEA, is the reference the tests compare it with).
template <typename T>
JointMatrix<T> mass_matrix(const ArmModel& model, const JointVector<T>& q,
                           const InertialParams<T>* params = nullptr) {
  using detail::Mat3;
  using detail::Vec3;
  const int n = model.dof();
  assert(q.size() == n);
  std::array<Mat3<T>, kMaxJoints> rot, inertia;  // parent-from-child; Ī about the link origin
  std::array<Vec3<T>, kMaxJoints> first_moment;  // h = m c [kg·m]
  std::array<T, kMaxJoints> mass;
  const Mat3<T> eye = Mat3<T>::Identity();
  // Ī of a mass m with first moment h about the point it is shifted from, to a point −r away
  // (r: the old point in the new frame), both in the same axes:
  //   Ī' = Ī + m (|r|² 1 − r rᵀ) + 2 (r · h) 1 − (r hᵀ + h rᵀ).
  for (int i = 0; i < n; ++i) {
    const ArmJoint& j = model.joints[static_cast<size_t>(i)];
    rot[i] = j.origin_rotation.cast<T>() * detail::axis_rotation(j.axis, q[i]);
    const Vec3<T> c = j.link.com_m.cast<T>();
    const Vec3<T> a = j.axis.cast<T>();
    const T m = T(j.link.mass_kg);
    Mat3<T> ic = params ? Mat3<T>(j.link.inertia_kg_m2.cast<T>() +
                                  params->armature_kg_m2[i] * a * a.transpose())
                        : Mat3<T>(j.effective_inertia_kg_m2().cast<T>());
    mass[i] = m;
    first_moment[i] = m * c;
    inertia[i] = ic + m * (c.dot(c) * eye - c * c.transpose());
    if (params && i == params->payload_joint) {
      const Vec3<T>& cp = params->payload_com_m;
      const T& mp = params->payload_mass_kg;
      mass[i] += mp;
      first_moment[i] += mp * cp;
      inertia[i] += params->payload_inertia_kg_m2 + mp * (cp.dot(cp) * eye - cp * cp.transpose());
    }
  }
  // Composites, tip to base (a child's index is greater than its parent's).
  for (int i = n - 1; i >= 0; --i) {
    const int p = model.joints[static_cast<size_t>(i)].parent;
    if (p < 0) continue;
    const Vec3<T> r = model.joints[static_cast<size_t>(i)].origin_translation_m.cast<T>();
    const Vec3<T> h = rot[i] * first_moment[i];
    mass[p] += mass[i];
    first_moment[p] += h + mass[i] * r;
    inertia[p] += rot[i] * inertia[i] * rot[i].transpose() +
                  mass[i] * (r.dot(r) * eye - r * r.transpose()) + T(2.0) * r.dot(h) * eye -
                  (r * h.transpose() + h * r.transpose());
  }
  JointMatrix<T> m = JointMatrix<T>::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    const Vec3<T> a = model.joints[static_cast<size_t>(i)].axis.cast<T>();
    // The spatial force (moment nn, force f) at link i's origin, in its frame, that a unit
    // acceleration of joint i needs from the composite of its subtree.
    Vec3<T> nn = inertia[i] * a;
    Vec3<T> f = a.cross(first_moment[i]);
    m(i, i) = a.dot(nn);
    for (int k = i; model.joints[static_cast<size_t>(k)].parent >= 0;) {
      const ArmJoint& jk = model.joints[static_cast<size_t>(k)];
      f = rot[k] * f;
      nn = rot[k] * nn + jk.origin_translation_m.cast<T>().cross(f);
      k = jk.parent;
      m(k, i) = m(i, k) = model.joints[static_cast<size_t>(k)].axis.cast<T>().dot(nn);
    }
  }
  return m;
}

namespace detail {

// M(q) by columns of RNEA (n passes): the reference for mass_matrix's composite-rigid-body
// pass.
template <typename T>
JointMatrix<T> mass_matrix_by_columns(const ArmModel& model, const JointVector<T>& q,
                                      const InertialParams<T>* params = nullptr) {
  const int n = model.dof();
  JointMatrix<T> m(n, n);
  const JointVector<T> zero = JointVector<T>::Zero(n);
  for (int c = 0; c < n; ++c) {
    JointVector<T> unit = JointVector<T>::Zero(n);
    unit[c] = T(1.0);
    m.col(c) = rnea<T>(model, q, zero, unit, Vec3<T>::Zero(), params);
  }
  // Symmetrise away rounding differences between the two triangles.
  const JointMatrix<T> sym = (m + m.transpose()) * T(0.5);
  return sym;
}

}  // namespace detail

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
