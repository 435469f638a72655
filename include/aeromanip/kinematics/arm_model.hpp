#pragma once
// Serial-arm model: a chain of N revolute joints mounted on the multirotor base {B}, ending at
// the gripper centre {E}. Constant description only (Pinocchio's Model); forward kinematics and
// Jacobians live in forward_kinematics.hpp.
//
// Frames: mount frame {M} = T_B_mount in {B}. Link frame {L_i} = {L_{i-1}} * T_parent_joint_i *
// Rot(axis_i, q_i), with {L_0} = {M}; {E} = {L_N} * T_last_E. The joint axis is expressed in the
// joint frame (and so in the child link frame, since the rotation is about that axis). Link
// inertial data (mass, centre of mass, inertia about the centre of mass) are expressed in the
// child link frame {L_i}.
//
// Length scale (the paper's domain randomisation "link lengths x[0.8, 1.2] with consistent
// inertial scaling"): scaled(s) multiplies every joint offset, the end-effector offset and every
// centre of mass by s, keeps link masses (they are dominated by the servos), and multiplies the
// inertias about the centres of mass by s^2, which is what a geometric similarity with
// unchanged mass gives (I = sum m_k r_k^2). The mount transform on the base is not scaled.

#include <Eigen/Core>
#include <array>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/symmetric_eigen.hpp"

namespace aeromanip {

/// Inertial description of one rigid link, expressed in its own link frame.
template <typename Scalar>
struct LinkInertia {
  Scalar mass_kg = Scalar(0);                                  ///< link mass
  Vector3<Scalar> com_m = Vector3<Scalar>::Zero();             ///< centre of mass in {L_i}
  Matrix3<Scalar> inertia_com_kgm2 = Matrix3<Scalar>::Zero();  ///< about the CoM, {L_i} axes

  /// Mass positive and finite, CoM finite, inertia symmetric positive definite and satisfying
  /// the triangle inequalities of principal moments (physically realisable).
  bool valid() const {
    if (!is_finite(mass_kg) || !(mass_kg > Scalar(0)) || !com_m.allFinite()) return false;
    if (!inertia_com_kgm2.allFinite()) return false;
    const Matrix3<Scalar>& I = inertia_com_kgm2;
    const Scalar scale = I.cwiseAbs().maxCoeff() + std::numeric_limits<Scalar>::min();
    if (!((I - I.transpose()).cwiseAbs().maxCoeff() <= Scalar(1e-6) * scale)) return false;
    const Vector3<Scalar> ev = symmetric_eigenvalues<Scalar, 3>(I);
    if (!(ev(0) > Scalar(0))) return false;
    const Scalar slack = Scalar(1e-6) * ev(2);
    return ev(0) + ev(1) >= ev(2) - slack;
  }
};

/// One revolute joint and the link it moves.
template <typename Scalar>
struct JointSpec {
  SE3<Scalar> T_parent_joint;  ///< joint frame in the parent link frame at q = 0
  Vector3<Scalar> axis = Vector3<Scalar>::UnitZ();  ///< unit axis in the joint frame
  Scalar lower_rad = -kPi<Scalar>;                  ///< joint limits, lower < upper
  Scalar upper_rad = kPi<Scalar>;                   ///< upper joint limit
  LinkInertia<Scalar> link;                         ///< the child link
};

/// Serial arm with N revolute joints (N = 3 for the paper's platform).
template <typename Scalar, int N = 3>
struct ArmModel {
  static_assert(N >= 1, "an arm has at least one joint");
  static constexpr int kJoints = N;                 ///< number of joints
  using JointVector = Eigen::Matrix<Scalar, N, 1>;  ///< joint angles or rates

  SE3<Scalar> T_B_mount;  ///< mount frame {M} in the base frame {B}
  std::array<JointSpec<Scalar>, static_cast<std::size_t>(N)>
      joints;                       ///< joints from the base outwards
  SE3<Scalar> T_last_E;             ///< gripper centre {E} in the last link frame
  Scalar length_scale = Scalar(1);  ///< product of all scaled() factors applied so far

  /// Every axis unit length (within 1e-4), limits ordered, transforms finite with orthonormal
  /// rotations, link inertias physically valid, scale positive.
  bool valid() const {
    using std::abs;
    const auto rot_ok = [](const SE3<Scalar>& T) {
      return T.is_finite() &&
             (T.rotation().transpose() * T.rotation() - Matrix3<Scalar>::Identity())
                     .cwiseAbs()
                     .maxCoeff() < Scalar(1e-4) &&
             T.rotation().determinant() > Scalar(0);
    };
    if (!rot_ok(T_B_mount) || !rot_ok(T_last_E)) return false;
    if (!is_finite(length_scale) || !(length_scale > Scalar(0))) return false;
    for (const auto& j : joints) {
      if (!rot_ok(j.T_parent_joint) || !j.axis.allFinite()) return false;
      if (!(abs(j.axis.norm() - Scalar(1)) < Scalar(1e-4))) return false;
      if (!is_finite(j.lower_rad) || !is_finite(j.upper_rad) || !(j.lower_rad < j.upper_rad))
        return false;
      if (!j.link.valid()) return false;
    }
    return true;
  }

  /// A copy with lengths scaled by s and inertias by s^2 (masses unchanged); see the header
  /// comment. s must be positive and finite (asserted).
  ArmModel scaled(Scalar s) const {
    AEROMANIP_ASSERT(is_finite(s) && s > Scalar(0));
    ArmModel out = *this;
    for (auto& j : out.joints) {
      j.T_parent_joint.translation() *= s;
      j.link.com_m *= s;
      j.link.inertia_com_kgm2 *= s * s;
    }
    out.T_last_E.translation() *= s;
    out.length_scale = length_scale * s;
    return out;
  }

  /// Sum of the link masses [kg].
  Scalar total_mass_kg() const {
    Scalar m(0);
    for (const auto& j : joints) m += j.link.mass_kg;
    return m;
  }

  /// True when every joint angle lies within its limits (and is finite).
  template <typename Derived>
  bool within_limits(const Eigen::MatrixBase<Derived>& q) const {
    if (q.size() != N) return false;
    for (int i = 0; i < N; ++i) {
      if (!(q(i) >= joints[static_cast<std::size_t>(i)].lower_rad &&
            q(i) <= joints[static_cast<std::size_t>(i)].upper_rad))
        return false;
    }
    return true;
  }

  /// Clamp joint angles to the limits; a NaN entry goes to the lower limit.
  JointVector clamp_to_limits(const JointVector& q) const {
    JointVector out;
    for (int i = 0; i < N; ++i) {
      const auto& j = joints[static_cast<std::size_t>(i)];
      out(i) = clamp_finite(q(i), j.lower_rad, j.upper_rad);
    }
    return out;
  }

  /// The same arm in another scalar type.
  template <typename Other>
  ArmModel<Other, N> cast() const {
    ArmModel<Other, N> out;
    out.T_B_mount = T_B_mount.template cast<Other>();
    out.T_last_E = T_last_E.template cast<Other>();
    out.length_scale = static_cast<Other>(length_scale);
    for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
      const auto& a = joints[i];
      auto& b = out.joints[i];
      b.T_parent_joint = a.T_parent_joint.template cast<Other>();
      b.axis = a.axis.template cast<Other>();
      b.lower_rad = static_cast<Other>(a.lower_rad);
      b.upper_rad = static_cast<Other>(a.upper_rad);
      b.link.mass_kg = static_cast<Other>(a.link.mass_kg);
      b.link.com_m = a.link.com_m.template cast<Other>();
      b.link.inertia_com_kgm2 = a.link.inertia_com_kgm2.template cast<Other>();
    }
    return out;
  }
};

}  // namespace aeromanip
