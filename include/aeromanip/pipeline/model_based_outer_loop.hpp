#pragma once
// A hand-written, model-based outer loop with the policy's interface: observation o(t) in,
// normalised action in [-1, 1]^(7+N) out. It is a documented baseline and the stimulus of the
// closed-loop tests before any trained policy exists; it is NOT the paper's RL policy.
//
// It inverts the kinematics of the default arm layout (shoulder pitch, elbow pitch, wrist roll;
// kinematics/platform.hpp): for a level base R_WE = Rz(yaw) Ry(q1 + q2) Rx(q3), so a goal with
// ZYX angles (roll_g, pitch_g, yaw_g) is met by
//   psi_d = yaw_g,  q3_d = roll_g,  q1_d = shoulder_rad (a fixed arm posture),  q2_d = pitch_g -
//   q1_d
// (clamped to the action ranges), and the base must sit at p_WB_d = p_WG - Rz(psi_d) p_BE(q_d)
// with p_BE the gripper position in {B} from forward kinematics. The translational loop is a PD
// on that base target plus a clamped integral of the gripper position error (which absorbs what
// the posture model ignores: base tilt, joint sag under load, payload):
//   a_d = wn^2 (p_WB_d - p_WB) - 2 zeta wn v_WB + ki * integral(p_WG - p_WE) dt
// with zero body-rate feed-forward. Every quantity comes from the observation (the goal's
// orientation is R_WG = R_WE R_EG with R_WE from forward kinematics at the observed attitude and
// joints), so it sees exactly what a trained policy sees. No heap, no exceptions.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/observation.hpp"

namespace aeromanip {

/// Hand-written outer loop with the policy's interface (is_outer_policy_v): the posture model
/// and translational PD + integral of this header's comment. A baseline and test stimulus, not
/// the paper's RL policy. Only for the 3-joint shoulder-elbow-wrist arm (N = 3).
template <typename Scalar, int N = 3>
class ModelBasedOuterLoop {
  static_assert(N == 3, "the posture model is written for the shoulder-elbow-wrist arm");

 public:
  /// A packed observation o(t).
  using ObservationVector = Eigen::Matrix<Scalar, ObservationLayout<N>::kSize, 1>;
  /// A normalised action in [-1, 1]^(7+N).
  using ActionVector = Eigen::Matrix<Scalar, ActionLayout<N>::kSize, 1>;

  /// Configuration; validate() says what is wrong.
  struct Params {
    /// The arm's kinematics (the posture model and the goal orientation use it).
    ArmModel<Scalar, N> arm;
    /// Action ranges: the physical action is encoded with them, the joint targets clamped to them.
    ActionParams<Scalar, N> action;
    Scalar dt_s = Scalar(0.01);               ///< policy period
    Scalar wn_rad_s = Scalar(2.0);            ///< translational loop natural frequency
    Scalar zeta = Scalar(1.0);                ///< and damping
    Scalar ki_per_s2 = Scalar(1.0);           ///< integral gain on the gripper error [1/s^2]
    Scalar integral_limit_m_s = Scalar(0.5);  ///< |integral| bound per axis [m s]
    Scalar shoulder_rad = Scalar(0.6);        ///< fixed shoulder posture (positive: arm down)

    /// nullptr when valid, otherwise what is wrong.
    const char* validate() const {
      const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
      if (!arm.valid()) return "model-based outer loop: arm invalid";
      if (!action.valid_for(arm)) return "model-based outer loop: action ranges invalid";
      if (!pos(dt_s) || !pos(wn_rad_s) || !pos(zeta)) return "model-based outer loop: gains";
      if (!is_finite(ki_per_s2) || ki_per_s2 < Scalar(0) || !is_finite(integral_limit_m_s) ||
          integral_limit_m_s < Scalar(0))
        return "model-based outer loop: integral gain or limit invalid";
      if (!is_finite(shoulder_rad)) return "model-based outer loop: shoulder posture invalid";
      return nullptr;
    }
  };

  /// Result of one update().
  struct Output {
    ActionVector action = ActionVector::Zero();  ///< normalised
    /// False when the observation could not be unpacked, the kinematics failed or the action was
    /// not finite; action is then zero (the centre of every range).
    bool valid = false;
  };

  /// Asserts p.validate() == nullptr; starts with a zero integral.
  explicit ModelBasedOuterLoop(const Params& p) : p_(p) {
    AEROMANIP_ASSERT(p.validate() == nullptr);
    reset();
  }

  /// Zero the integral of the gripper position error.
  void reset() noexcept { integral_.setZero(); }

  /// One policy step (period Params::dt_s): the normalised action for observation o.
  Output update(const ObservationVector& o) noexcept {
    using L = ActionLayout<N>;
    Output out;
    const ObservationFields<Scalar, N> f = unpack_observation<Scalar, N>(o);
    if (!f.valid) return out;
    // Goal orientation from the observation.
    const ArmFrames<Scalar, N> fk =
        forward_kinematics(p_.arm, SE3<Scalar>(f.R_WB, Vector3<Scalar>::Zero()), f.theta_rad);
    if (!fk.valid) return out;
    const Matrix3<Scalar> R_WG = fk.T_WE.rotation() * f.R_EG;
    const Vector3<Scalar> rpy_g = euler_zyx_from_rotation(R_WG);
    // Posture.
    Eigen::Matrix<Scalar, N, 1> q_d;
    q_d(0) = p_.shoulder_rad;
    q_d(1) = rpy_g(1) - p_.shoulder_rad;
    q_d(2) = rpy_g(0);
    for (int i = 0; i < N; ++i)
      q_d(i) = clamp_finite(q_d(i), p_.action.low(L::kJoints + i), p_.action.high(L::kJoints + i));
    const Scalar psi_d = rpy_g(2);
    const ArmFrames<Scalar, N> fk_d = forward_kinematics(p_.arm, SE3<Scalar>(), q_d);
    if (!fk_d.valid) return out;
    const Vector3<Scalar> p_BE = fk_d.T_WE.translation();
    const Matrix3<Scalar> Rz = rotation_about_axis(Vector3<Scalar>::UnitZ(), psi_d);
    // Base target error: (p_WG - p_WB) - Rz p_BE.
    const Vector3<Scalar> e_base = f.p_goal_minus_base_W - Rz * p_BE;
    for (int k = 0; k < 3; ++k)
      integral_(k) = clamp_finite(integral_(k) + f.p_goal_minus_ee_W(k) * p_.dt_s,
                                  -p_.integral_limit_m_s, p_.integral_limit_m_s);
    const Scalar kp = p_.wn_rad_s * p_.wn_rad_s, kd = Scalar(2) * p_.zeta * p_.wn_rad_s;
    const Vector3<Scalar> a_d = kp * e_base - kd * f.v_WB + p_.ki_per_s2 * integral_;
    ActionVector phys;
    phys.template segment<3>(L::kAccel) = a_d;
    phys.template segment<3>(L::kBodyRate).setZero();
    phys(L::kYaw) = psi_d;
    phys.template segment<N>(L::kJoints) = q_d;
    out.action = encode_action(p_.action, phys);
    out.valid = out.action.allFinite();
    return out;
  }

  /// The parameters given at construction.
  const Params& params() const noexcept { return p_; }

 private:
  Params p_;
  Vector3<Scalar> integral_ = Vector3<Scalar>::Zero();
};

}  // namespace aeromanip
