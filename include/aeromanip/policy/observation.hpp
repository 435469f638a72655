#pragma once
// Policy observation o(t) (the paper's eq. obs_vec): the ONE function that a trainer, an
// evaluator and the firmware pipeline all call, so training-time and deployment-time inputs are
// identical by construction.
//
// Stable API (the MLP evaluator, the pipeline and the trainers rely on these names):
//   PolicyState<Scalar, N>              measured base pose/velocity/rates + joint angles/rates
//   ObservationLayout<N>                offsets of every block (kSize = 27 + 2N, 33 for N = 3)
//   Observation<Scalar, N>              {o, valid}
//   build_observation(model, state, T_WG)     forward kinematics inside, then the packing below
//   build_observation(state, T_WE, T_WG)      when the caller already has the end-effector pose
//   end_effector_state(model, state)          T_WE and v_WE from the kinematics (for rewards)
//   goal_from_position_rpy(p_WG, rpy)         the paper's goal G = [p_g, (phi, theta, psi)] -> SE3
//   unpack_observation(o)                     the blocks back in physical units (tests, logging)
//
// Element order (N joints; N = 3 gives the paper's 33 numbers). Frames as docs/conventions.md:
// {W} world (z up), {B} base (FLU), {E} gripper centre, {G} goal. R(r, c) is row r, column c.
//   index          block                             value
//   0  .. 2        (p_WG - p_WB) / 10                goal minus base position, {W}, [10 m]
//   3  .. 8        vec(R_WB(:, 0:2))                 [R00 R10 R20 R01 R11 R21] (COLUMNS 0 and 1)
//   9  .. 11       v_WB / 10                         base velocity in {W}, [10 m/s]
//   12 .. 14       omega_B                           base body rates in {B}, [rad/s], unscaled
//   15 .. 17       (p_WG - p_WE) / 10                goal minus end-effector position, {W}
//   18 .. 26       vec(R_WE^T R_WG)                  all 9 entries, column-major: index 18 + 3c + r
//   27 .. 27+N-1   theta                             joint angles [rad]
//   27+N .. 26+2N  theta_dot                         joint rates [rad/s]
//
// Vectorisation trap: the paper writes R(:, 0:2) and vec(.), i.e. COLUMNS stacked (Eigen's
// natural storage order; rotation_to_6d / rotation_to_9d in geometry/rotation.hpp). A Python
// trainer must write R[..., :, :2].transpose(-1, -2).reshape(-1, 6) and
// M.transpose(-1, -2).reshape(-1, 9); torch's R[..., :, :2].reshape(-1, 6) and pytorch3d's
// matrix_to_rotation_6d (which takes the first two ROWS) give the transpose layout and a policy
// trained that way is silently wrong here. tests/policy/test_observation.cpp pins the order.
//
// Bad input: any non-finite field (state, T_WE or goal) gives o = 0 and valid = false; nothing
// here allocates, throws or reads a clock. Rotations are assumed orthonormal (not re-checked on
// the control path).

#include <Eigen/Core>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"

namespace aeromanip {

/// Index table of the observation, see the header comment.
template <int N>
struct ObservationLayout {
  static_assert(N >= 1, "an arm has at least one joint");
  static constexpr int kGoalMinusBase = 0;    ///< 3: (p_WG - p_WB) / 10
  static constexpr int kBaseRotation6d = 3;   ///< 6: vec(R_WB(:, 0:2))
  static constexpr int kBaseVelocity = 9;     ///< 3: v_WB / 10
  static constexpr int kBaseRates = 12;       ///< 3: omega_B
  static constexpr int kGoalMinusEE = 15;     ///< 3: (p_WG - p_WE) / 10
  static constexpr int kRotationEG9d = 18;    ///< 9: vec(R_WE^T R_WG)
  static constexpr int kJointAngles = 27;     ///< N: theta
  static constexpr int kJointRates = 27 + N;  ///< N: theta_dot
  static constexpr int kSize = 27 + 2 * N;    ///< 33 for the paper's 3-DoF arm
};

/// Divisor applied to positions [m] and to the base velocity [m/s] (the paper's "/10").
template <typename Scalar>
constexpr Scalar kObservationLinearScale = Scalar(10);

/// Measured state the observation and the reward are built from.
template <typename Scalar, int N>
struct PolicyState {
  /// One value per arm joint.
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  SE3<Scalar> T_WB;                                   ///< base pose in {W}
  Vector3<Scalar> v_WB = Vector3<Scalar>::Zero();     ///< base velocity, expressed in {W} [m/s]
  Vector3<Scalar> omega_B = Vector3<Scalar>::Zero();  ///< base body rates, in {B} [rad/s]
  JointVector theta_rad = JointVector::Zero();        ///< joint angles
  JointVector theta_dot_rad_s = JointVector::Zero();  ///< joint rates

  /// True when every field is finite.
  bool is_finite() const noexcept {
    return T_WB.is_finite() && v_WB.allFinite() && omega_B.allFinite() && theta_rad.allFinite() &&
           theta_dot_rad_s.allFinite();
  }
};

/// The observation vector and its status.
template <typename Scalar, int N>
struct Observation {
  /// The packed observation, in the order of ObservationLayout.
  using Vector = Eigen::Matrix<Scalar, ObservationLayout<N>::kSize, 1>;
  /// o(t), packed as in the header comment.
  Vector o = Vector::Zero();
  bool valid = false;  ///< false for non-finite input; o is then all zeros
};

/// The paper's goal G = [p_WG, (roll, pitch, yaw)] as a pose, R_WG = Rz(yaw) Ry(pitch) Rx(roll).
template <typename Scalar>
inline SE3<Scalar> goal_from_position_rpy(const Vector3<Scalar>& p_WG,
                                          const Vector3<Scalar>& rpy_rad) noexcept {
  return SE3<Scalar>(rotation_from_euler_zyx(rpy_rad), p_WG);
}

/// Build o(t) from the state, the end-effector pose T_WE (e.g. forward_kinematics(...).T_WE, or a
/// simulator's site pose) and the goal T_WG. This is the single packing routine.
template <typename Scalar, int N>
inline Observation<Scalar, N> build_observation(const PolicyState<Scalar, N>& s,
                                                const SE3<Scalar>& T_WE,
                                                const SE3<Scalar>& T_WG) noexcept {
  using L = ObservationLayout<N>;
  Observation<Scalar, N> out;
  if (!s.is_finite() || !T_WE.is_finite() || !T_WG.is_finite()) return out;
  const Scalar inv = Scalar(1) / kObservationLinearScale<Scalar>;
  const Vector3<Scalar>& p_WG = T_WG.translation();
  out.o.template segment<3>(L::kGoalMinusBase) = (p_WG - s.T_WB.translation()) * inv;
  out.o.template segment<6>(L::kBaseRotation6d) = rotation_to_6d(s.T_WB.rotation());
  out.o.template segment<3>(L::kBaseVelocity) = s.v_WB * inv;
  out.o.template segment<3>(L::kBaseRates) = s.omega_B;
  out.o.template segment<3>(L::kGoalMinusEE) = (p_WG - T_WE.translation()) * inv;
  const Matrix3<Scalar> R_EG = T_WE.rotation().transpose() * T_WG.rotation();
  out.o.template segment<9>(L::kRotationEG9d) = rotation_to_9d(R_EG);
  out.o.template segment<N>(L::kJointAngles) = s.theta_rad;
  out.o.template segment<N>(L::kJointRates) = s.theta_dot_rad_s;
  out.valid = true;
  return out;
}

/// Build o(t) with the end-effector pose from the arm's forward kinematics.
template <typename Scalar, int N>
inline Observation<Scalar, N> build_observation(const ArmModel<Scalar, N>& model,
                                                const PolicyState<Scalar, N>& s,
                                                const SE3<Scalar>& T_WG) noexcept {
  if (!s.is_finite()) return Observation<Scalar, N>{};
  const ArmFrames<Scalar, N> f = forward_kinematics(model, s.T_WB, s.theta_rad);
  if (!f.valid) return Observation<Scalar, N>{};
  return build_observation(s, f.T_WE, T_WG);
}

/// End-effector pose and velocity (in {W}) of a state, from the kinematics.
template <typename Scalar>
struct EndEffectorState {
  /// Pose of the gripper centre {E} in {W}.
  SE3<Scalar> T_WE;
  Vector3<Scalar> v_WE = Vector3<Scalar>::Zero();      ///< velocity of the origin of {E}, {W}
  Vector3<Scalar> omega_WE = Vector3<Scalar>::Zero();  ///< angular velocity of {E}, {W}
  /// False when the state was not finite or the kinematics failed; the other fields are then
  /// zero / identity.
  bool valid = false;
};

/// End-effector pose and twist in {W} of a state (forward kinematics from the base pose and the
/// joint angles); valid = false for non-finite state.
template <typename Scalar, int N>
inline EndEffectorState<Scalar> end_effector_state(const ArmModel<Scalar, N>& model,
                                                   const PolicyState<Scalar, N>& s) noexcept {
  EndEffectorState<Scalar> e;
  if (!s.is_finite()) return e;
  const ArmFrames<Scalar, N> f = forward_kinematics(model, s.T_WB, s.theta_rad);
  const EndEffectorTwist<Scalar> tw = end_effector_twist(f, s.v_WB, s.omega_B, s.theta_dot_rad_s);
  if (!f.valid || !tw.valid) return e;
  e.T_WE = f.T_WE;
  e.v_WE = tw.v_WE;
  e.omega_WE = tw.omega_WE;
  e.valid = true;
  return e;
}

/// The observation's blocks back in physical units (inverse of the packing; the rotations come
/// back exactly as packed, R_WB through Gram-Schmidt of its two columns).
template <typename Scalar, int N>
struct ObservationFields {
  Vector3<Scalar> p_goal_minus_base_W;  ///< [m]
  /// Base attitude, body to world, rebuilt from its two packed columns (Gram-Schmidt).
  Matrix3<Scalar> R_WB;
  Vector3<Scalar> v_WB;               ///< [m/s]
  Vector3<Scalar> omega_B;            ///< [rad/s]
  Vector3<Scalar> p_goal_minus_ee_W;  ///< [m]
  Matrix3<Scalar> R_EG;               ///< R_WE^T R_WG
  /// Joint angles [rad].
  Eigen::Matrix<Scalar, N, 1> theta_rad;
  /// Joint rates [rad/s].
  Eigen::Matrix<Scalar, N, 1> theta_dot_rad_s;
  bool valid = false;  ///< false when the 6-D block is degenerate or non-finite
};

/// The blocks of an observation in physical units (the inverse of build_observation()).
template <typename Scalar, int N>
inline ObservationFields<Scalar, N> unpack_observation(
    const Eigen::Matrix<Scalar, ObservationLayout<N>::kSize, 1>& o) noexcept {
  using L = ObservationLayout<N>;
  ObservationFields<Scalar, N> f;
  const Scalar k = kObservationLinearScale<Scalar>;
  f.p_goal_minus_base_W = o.template segment<3>(L::kGoalMinusBase) * k;
  const RotationFrom6d<Scalar> r = rotation_from_6d(o.template segment<6>(L::kBaseRotation6d));
  f.R_WB = r.R;
  f.v_WB = o.template segment<3>(L::kBaseVelocity) * k;
  f.omega_B = o.template segment<3>(L::kBaseRates);
  f.p_goal_minus_ee_W = o.template segment<3>(L::kGoalMinusEE) * k;
  for (int c = 0; c < 3; ++c)
    for (int rr = 0; rr < 3; ++rr) f.R_EG(rr, c) = o(L::kRotationEG9d + 3 * c + rr);
  f.theta_rad = o.template segment<N>(L::kJointAngles);
  f.theta_dot_rad_s = o.template segment<N>(L::kJointRates);
  f.valid = r.valid && o.allFinite();
  return f;
}

}  // namespace aeromanip
