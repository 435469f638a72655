#pragma once
// Rewards, penalties, episode termination and goal sampling of the paper's RL formulation
// (eqs. rew_gen, penalty_gen, eqr_prog, rgeneral, rnear, r_total and Table "Reward and Penalty
// Configurations"). Training-side code: usable by our trainer and by anyone else's; nothing here
// allocates or throws, but it is not on the flight control path.
//
// Stable API:
//   two_scale_reward(x2, TwoScaleCoefficients)  r = r1 exp(-r2 x^2) + r3 exp(-r4 x^2)
//   penalty(x2, PenaltyCoefficients)            p = p1 (exp(-p2 x^2) - 1)   (always <= 0)
//   RewardParams<Scalar>                        every coefficient, defaults = the paper's table
//   RewardInput<Scalar, N>, RewardHistory<Scalar, N>, RewardTerms<Scalar>
//   make_reward_input(model, state, T_WG, action)   end-effector pose/velocity from kinematics
//   compute_reward(params, input, history)      total and every term (pure function)
//   RewardTracker<Scalar, N>                    keeps the history across steps (reset/update)
//   check_termination(step, distance, params)   500 steps or |p_G - p_E| > 5.5 m
//   sample_goal(params, urng)                   the paper's goal distribution
//
// x^2 is the SQUARED EUCLIDEAN NORM when x is a vector (|x|^2 = x^T x), the square when x is a
// scalar. The x of every term (Table):
//   r_pos     p_WG - p_WE                    (10, 10, 2, 2)
//   r_ori     2 acos(|q_WE . q_WG|), geodesic_angle (radians, in [0, pi])    (20, 5, 4, 1)
//   r_linvel  v_WB                            (1, 5, 0, 0)
//   r_angvel  omega_B (measured)              (1.5, 2, 0, 0)
//   r_jvel    theta_dot                       (2, 5, 0, 0)
//   r_eevel   v_WE (velocity of {E}'s origin in {W})   (0.5, 5, 0.5, 2)
//   r_up      1 - e3^T R_WB e3 = 1 - R_WB(2,2)          (2.5, 5, 2.5, 2)
//   p_|a|     a_d            (4, 1)      p_da   a_d(t) - a_d(t-1)          (4, 5)
//   p_|w|     omega_d        (4, 5)      p_dw   omega_d(t) - omega_d(t-1)  (4, 12)
//   p_|psi|   psi_d          (2, 5)      p_dpsi psi_d(t) - psi_d(t-1)      (4, 12)
//                                        p_dth  theta_d(t) - theta_d(t-1)  (4, 12)
// Action units: by default the penalties see the decoded PHYSICAL action (the paper's symbols
// a_d [m/s^2], omega_d [rad/s], psi_d, theta_d [rad]); with penalize_normalized_action = true
// they see the clipped network output in [-1, 1] instead (what many Aerial Gym / Isaac tasks do).
// The paper does not say which; both are offered and docs/policy.md discusses it. In physical
// mode the yaw difference is wrapped to (-pi, pi] (a command crossing +-pi is a small change).
//
//   r_prog    = 50 dE if dE > 0 else 100 dE,   dE = |e(t-1)| - |e(t)|,  e = p_WG - p_WE
//   r_general = k_pos r_pos + k_ori r_ori + k_pen (sum of the 7 penalties) + r_up + r_linvel
//               + r_angvel + r_eevel + r_jvel,            k_pos = 50, k_ori = 3, k_pen = 2.5
//   r_near    = r_ori + r_linvel + r_angvel + r_eevel + r_jvel + (sum of the 7 penalties)
//   r_total   = r_prog + (r_pos r_near + r_general) / 100
//
// First step of an episode (history.has_previous == false): the previous action is taken equal
// to the current one (delta penalties are 0) and |e(t-1)| = |e(t)| (r_prog = 0).
// Non-finite input: every term 0 and valid = false (the history is left unchanged by the tracker).

#include <Eigen/Core>
#include <random>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/observation.hpp"

namespace aeromanip {

/// Coefficients of r = r1 exp(-r2 x^2) + r3 exp(-r4 x^2).
template <typename Scalar>
struct TwoScaleCoefficients {
  /** @var TwoScaleCoefficients::r2
      Decay rate of the first term [1 / unit of x^2], >= 0. */
  /** @var TwoScaleCoefficients::r3
      Weight of the second term (the value at x = 0 is r1 + r3). */
  /** @var TwoScaleCoefficients::r4
      Decay rate of the second term [1 / unit of x^2], >= 0. */
  /// Weight of the first term.
  Scalar r1, r2, r3, r4;
};

/// Coefficients of p = p1 (exp(-p2 x^2) - 1).
template <typename Scalar>
struct PenaltyCoefficients {
  /** @var PenaltyCoefficients::p2
      Rate at which the penalty saturates [1 / unit of x^2], >= 0. */
  /// Magnitude: the penalty tends to -p1 for large x.
  Scalar p1, p2;
};

/// The paper's two-scale reward (eq. rew_gen) of a squared magnitude x2 = x^2 (or |x|^2).
template <typename Scalar>
inline Scalar two_scale_reward(Scalar x2, const TwoScaleCoefficients<Scalar>& c) noexcept {
  using std::exp;
  return c.r1 * exp(-c.r2 * x2) + c.r3 * exp(-c.r4 * x2);
}

/// The paper's penalty (eq. penalty_gen) of a squared magnitude x2; in [-p1, 0].
template <typename Scalar>
inline Scalar penalty(Scalar x2, const PenaltyCoefficients<Scalar>& c) noexcept {
  using std::exp;
  return c.p1 * (exp(-c.p2 * x2) - Scalar(1));
}

/// Every coefficient; the defaults are the paper's Table and equations.
template <typename Scalar>
struct RewardParams {
  /// r_pos of |p_WG - p_WE|^2 [m^2].
  TwoScaleCoefficients<Scalar> pos{Scalar(10), Scalar(10), Scalar(2), Scalar(2)};
  /// r_ori of the squared geodesic angle between R_WE and R_WG [rad^2].
  TwoScaleCoefficients<Scalar> ori{Scalar(20), Scalar(5), Scalar(4), Scalar(1)};
  /// r_linvel of |v_WB|^2 [m^2/s^2].
  TwoScaleCoefficients<Scalar> linvel{Scalar(1), Scalar(5), Scalar(0), Scalar(0)};
  /// r_angvel of |omega_B|^2 [rad^2/s^2].
  TwoScaleCoefficients<Scalar> angvel{Scalar(1.5), Scalar(2), Scalar(0), Scalar(0)};
  /// r_jvel of |theta_dot|^2 [rad^2/s^2].
  TwoScaleCoefficients<Scalar> jvel{Scalar(2), Scalar(5), Scalar(0), Scalar(0)};
  /// r_eevel of |v_WE|^2 [m^2/s^2].
  TwoScaleCoefficients<Scalar> eevel{Scalar(0.5), Scalar(5), Scalar(0.5), Scalar(2)};
  /// r_up of (1 - R_WB(2,2))^2 (uprightness of the base).
  TwoScaleCoefficients<Scalar> up{Scalar(2.5), Scalar(5), Scalar(2.5), Scalar(2)};
  /// Penalty on |a_d|^2.
  PenaltyCoefficients<Scalar> accel{Scalar(4), Scalar(1)};
  /// Penalty on |omega_d|^2.
  PenaltyCoefficients<Scalar> body_rate{Scalar(4), Scalar(5)};
  /// Penalty on psi_d^2.
  PenaltyCoefficients<Scalar> yaw{Scalar(2), Scalar(5)};
  /// Penalty on |a_d(t) - a_d(t-1)|^2.
  PenaltyCoefficients<Scalar> delta_accel{Scalar(4), Scalar(5)};
  /// Penalty on |omega_d(t) - omega_d(t-1)|^2.
  PenaltyCoefficients<Scalar> delta_body_rate{Scalar(4), Scalar(12)};
  /// Penalty on (psi_d(t) - psi_d(t-1))^2 (wrapped to (-pi, pi] in physical mode).
  PenaltyCoefficients<Scalar> delta_yaw{Scalar(4), Scalar(12)};
  /// Penalty on |theta_d(t) - theta_d(t-1)|^2.
  PenaltyCoefficients<Scalar> delta_joint{Scalar(4), Scalar(12)};
  Scalar progress_gain_toward = Scalar(50);  ///< r_prog gain for dE > 0
  Scalar progress_gain_away = Scalar(100);   ///< r_prog gain for dE <= 0
  /// Weight of r_pos in r_general.
  Scalar k_pos = Scalar(50);
  /// Weight of r_ori in r_general.
  Scalar k_ori = Scalar(3);
  /// Weight of the penalty sum in r_general.
  Scalar k_pen = Scalar(2.5);
  Scalar total_divisor = Scalar(100);       ///< the "/ 100" of r_total
  bool penalize_normalized_action = false;  ///< see the header comment
  // Episode termination (Sec. "Policy Training Procedure and Setup").
  /// Steps after which an episode ends (a time limit), > 0.
  int max_episode_steps = 500;
  /// End-effector-goal distance above which an episode fails [m], > 0.
  Scalar max_ee_goal_distance_m = Scalar(5.5);

  /// All coefficients finite, exponents r2, r4, p2 >= 0 (bounded terms), gains and limits > 0.
  bool valid() const noexcept {
    const auto ok2 = [](const TwoScaleCoefficients<Scalar>& c) {
      return is_finite(c.r1) && is_finite(c.r3) && is_finite(c.r2) && is_finite(c.r4) &&
             c.r2 >= Scalar(0) && c.r4 >= Scalar(0);
    };
    const auto okp = [](const PenaltyCoefficients<Scalar>& c) {
      return is_finite(c.p1) && is_finite(c.p2) && c.p2 >= Scalar(0);
    };
    return ok2(pos) && ok2(ori) && ok2(linvel) && ok2(angvel) && ok2(jvel) && ok2(eevel) &&
           ok2(up) && okp(accel) && okp(body_rate) && okp(yaw) && okp(delta_accel) &&
           okp(delta_body_rate) && okp(delta_yaw) && okp(delta_joint) &&
           is_finite(progress_gain_toward) && is_finite(progress_gain_away) && is_finite(k_pos) &&
           is_finite(k_ori) && is_finite(k_pen) && is_finite(total_divisor) &&
           total_divisor != Scalar(0) && max_episode_steps > 0 &&
           is_finite(max_ee_goal_distance_m) && max_ee_goal_distance_m > Scalar(0);
  }
};

/// What one reward evaluation needs at step t.
template <typename Scalar, int N>
struct RewardInput {
  PolicyState<Scalar, N> state;                    ///< base and joints (measured)
  SE3<Scalar> T_WE;                                ///< end-effector pose
  Vector3<Scalar> v_WE = Vector3<Scalar>::Zero();  ///< end-effector velocity in {W}
  SE3<Scalar> T_WG;                                ///< goal pose
  DecodedAction<Scalar, N> action;                 ///< A(t), as decoded
};

/// What the previous step left behind.
template <typename Scalar, int N>
struct RewardHistory {
  DecodedAction<Scalar, N> previous_action;  ///< A(t-1)
  Scalar previous_distance_m = Scalar(0);    ///< |p_WG - p_WE| at t-1
  bool has_previous = false;                 ///< false on an episode's first step
};

/// The total and every term, for logging.
template <typename Scalar>
struct RewardTerms {
  /** @var RewardTerms::ori
      Orientation reward r_ori (geodesic angle between R_WE and R_WG). */
  /** @var RewardTerms::linvel
      Base velocity reward r_linvel. */
  /** @var RewardTerms::angvel
      Base body-rate reward r_angvel. */
  /** @var RewardTerms::jvel
      Joint-rate reward r_jvel. */
  /** @var RewardTerms::eevel
      End-effector velocity reward r_eevel. */
  /** @var RewardTerms::up
      Uprightness reward r_up. */
  /// Position reward r_pos. The seven rewards and the seven penalties here are unweighted;
  /// general, near and total combine them as the header comment says.
  Scalar pos = Scalar(0), ori = Scalar(0), linvel = Scalar(0), angvel = Scalar(0), jvel = Scalar(0),
         eevel = Scalar(0), up = Scalar(0);
  /** @var RewardTerms::pen_body_rate
      Penalty on omega_d. */
  /** @var RewardTerms::pen_yaw
      Penalty on psi_d. */
  /** @var RewardTerms::pen_delta_accel
      Penalty on the change of a_d. */
  /** @var RewardTerms::pen_delta_body_rate
      Penalty on the change of omega_d. */
  /** @var RewardTerms::pen_delta_yaw
      Penalty on the change of psi_d. */
  /** @var RewardTerms::pen_delta_joint
      Penalty on the change of theta_d. */
  /// Penalty on a_d (each penalty is <= 0).
  Scalar pen_accel = Scalar(0), pen_body_rate = Scalar(0), pen_yaw = Scalar(0),
         pen_delta_accel = Scalar(0), pen_delta_body_rate = Scalar(0), pen_delta_yaw = Scalar(0),
         pen_delta_joint = Scalar(0);
  Scalar penalties = Scalar(0);  ///< sum of the 7 penalties
  /** @var RewardTerms::general
      r_general: k_pos r_pos + k_ori r_ori + k_pen penalties + r_up + the velocity terms. */
  /** @var RewardTerms::near
      r_near: the terms that r_total weights by r_pos. */
  /** @var RewardTerms::total
      r_total = r_prog + (r_pos r_near + r_general) / total_divisor: the step's reward. */
  /// r_prog, the asymmetric progress reward.
  Scalar prog = Scalar(0), general = Scalar(0), near = Scalar(0), total = Scalar(0);
  Scalar distance_m = Scalar(0);  ///< |p_WG - p_WE| at t
  Scalar progress_m = Scalar(0);  ///< dE = |e(t-1)| - |e(t)|
  Scalar angle_rad = Scalar(0);   ///< geodesic angle between R_WE and R_WG
  /// False for non-finite input (every term is then 0).
  bool valid = false;
};

/// Reward input with the end-effector pose and velocity from the arm's kinematics.
template <typename Scalar, int N>
inline RewardInput<Scalar, N> make_reward_input(const ArmModel<Scalar, N>& model,
                                                const PolicyState<Scalar, N>& state,
                                                const SE3<Scalar>& T_WG,
                                                const DecodedAction<Scalar, N>& action) noexcept {
  RewardInput<Scalar, N> in;
  in.state = state;
  in.T_WG = T_WG;
  in.action = action;
  const EndEffectorState<Scalar> e = end_effector_state(model, state);
  in.T_WE = e.T_WE;
  in.v_WE = e.v_WE;
  if (!e.valid) in.v_WE.setConstant(std::numeric_limits<Scalar>::quiet_NaN());  // -> invalid
  return in;
}

namespace detail {
template <typename Scalar, int N>
inline bool action_finite(const DecodedAction<Scalar, N>& a) noexcept {
  return a.physical.allFinite() && a.normalized.allFinite();
}
}  // namespace detail

/// The paper's reward at step t; see the header comment for every formula.
template <typename Scalar, int N>
inline RewardTerms<Scalar> compute_reward(const RewardParams<Scalar>& p,
                                          const RewardInput<Scalar, N>& in,
                                          const RewardHistory<Scalar, N>& h) noexcept {
  using L = ActionLayout<N>;
  RewardTerms<Scalar> t;
  if (!in.state.is_finite() || !in.T_WE.is_finite() || !in.v_WE.allFinite() ||
      !in.T_WG.is_finite() || !detail::action_finite(in.action))
    return t;
  if (h.has_previous &&
      (!detail::action_finite(h.previous_action) || !is_finite(h.previous_distance_m)))
    return t;

  // Task terms.
  const Vector3<Scalar> e = in.T_WG.translation() - in.T_WE.translation();
  const Scalar d2 = e.squaredNorm();
  using std::sqrt;
  t.distance_m = sqrt(d2);
  t.pos = two_scale_reward(d2, p.pos);
  const Quaternion<Scalar> q_WE(in.T_WE.rotation());
  const Quaternion<Scalar> q_WG(in.T_WG.rotation());
  t.angle_rad = geodesic_angle(q_WE, q_WG);
  t.ori = two_scale_reward(t.angle_rad * t.angle_rad, p.ori);
  t.linvel = two_scale_reward(in.state.v_WB.squaredNorm(), p.linvel);
  t.angvel = two_scale_reward(in.state.omega_B.squaredNorm(), p.angvel);
  t.jvel = two_scale_reward(in.state.theta_dot_rad_s.squaredNorm(), p.jvel);
  t.eevel = two_scale_reward(in.v_WE.squaredNorm(), p.eevel);
  const Scalar tilt = Scalar(1) - in.state.T_WB.rotation()(2, 2);  // 1 - e3^T R_WB e3
  t.up = two_scale_reward(tilt * tilt, p.up);

  // Action penalties, on physical or normalised values.
  const bool norm = p.penalize_normalized_action;
  const auto& cur = norm ? in.action.normalized : in.action.physical;
  const auto& prev_action = h.has_previous ? h.previous_action : in.action;
  const auto& prev = norm ? prev_action.normalized : prev_action.physical;
  t.pen_accel = penalty(cur.template segment<3>(L::kAccel).squaredNorm(), p.accel);
  t.pen_body_rate = penalty(cur.template segment<3>(L::kBodyRate).squaredNorm(), p.body_rate);
  t.pen_yaw = penalty(cur(L::kYaw) * cur(L::kYaw), p.yaw);
  t.pen_delta_accel = penalty(
      (cur.template segment<3>(L::kAccel) - prev.template segment<3>(L::kAccel)).squaredNorm(),
      p.delta_accel);
  t.pen_delta_body_rate =
      penalty((cur.template segment<3>(L::kBodyRate) - prev.template segment<3>(L::kBodyRate))
                  .squaredNorm(),
              p.delta_body_rate);
  Scalar dpsi = cur(L::kYaw) - prev(L::kYaw);
  if (!norm) dpsi = wrap_angle(dpsi);
  t.pen_delta_yaw = penalty(dpsi * dpsi, p.delta_yaw);
  t.pen_delta_joint = penalty(
      (cur.template segment<N>(L::kJoints) - prev.template segment<N>(L::kJoints)).squaredNorm(),
      p.delta_joint);
  t.penalties = t.pen_accel + t.pen_body_rate + t.pen_yaw + t.pen_delta_accel +
                t.pen_delta_body_rate + t.pen_delta_yaw + t.pen_delta_joint;

  // Progress (asymmetric), aggregation.
  t.progress_m = h.has_previous ? h.previous_distance_m - t.distance_m : Scalar(0);
  t.prog =
      (t.progress_m > Scalar(0) ? p.progress_gain_toward : p.progress_gain_away) * t.progress_m;
  const Scalar vel_terms = t.linvel + t.angvel + t.eevel + t.jvel;
  t.general = p.k_pos * t.pos + p.k_ori * t.ori + p.k_pen * t.penalties + t.up + vel_terms;
  t.near = t.ori + vel_terms + t.penalties;
  t.total = t.prog + (t.pos * t.near + t.general) / p.total_divisor;
  t.valid = true;
  return t;
}

/// Keeps A(t-1) and |e(t-1)| between steps. reset() at every episode start.
template <typename Scalar, int N>
class RewardTracker {
 public:
  /// Empty history (the first update() is an episode's first step).
  explicit RewardTracker(const RewardParams<Scalar>& params = RewardParams<Scalar>()) noexcept
      : params_(params) {}

  /// Forget the history: the next update() is an episode's first step.
  void reset() noexcept { history_ = RewardHistory<Scalar, N>(); }

  /// Reward of this step; on success the step becomes the history of the next one.
  RewardTerms<Scalar> update(const RewardInput<Scalar, N>& in) noexcept {
    const RewardTerms<Scalar> t = compute_reward(params_, in, history_);
    if (t.valid) {
      history_.previous_action = in.action;
      history_.previous_distance_m = t.distance_m;
      history_.has_previous = true;
    }
    return t;
  }

  /// The coefficients given at construction.
  const RewardParams<Scalar>& params() const noexcept { return params_; }
  /// What the last valid update() left for the next one.
  const RewardHistory<Scalar, N>& history() const noexcept { return history_; }

 private:
  RewardParams<Scalar> params_;
  RewardHistory<Scalar, N> history_;
};

/// Episode end (the paper: 500 steps, or end-effector-goal distance above 5.5 m).
struct Termination {
  /// The episode ends: time_limit, too_far or invalid.
  bool done = false;
  bool time_limit = false;  ///< step limit reached: a truncation (bootstrap the value)
  bool too_far = false;     ///< distance above the limit: a failure
  bool invalid = false;     ///< non-finite distance: treated as a failure
};

/// `steps_taken` counts the steps already executed in this episode (1 after the first step);
/// the episode ends when steps_taken >= max_episode_steps or distance_m > max distance.
template <typename Scalar>
inline Termination check_termination(int steps_taken, Scalar ee_goal_distance_m,
                                     const RewardParams<Scalar>& p) noexcept {
  Termination t;
  t.time_limit = steps_taken >= p.max_episode_steps;
  t.invalid = !is_finite(ee_goal_distance_m);
  t.too_far = !t.invalid && ee_goal_distance_m > p.max_ee_goal_distance_m;
  t.done = t.time_limit || t.too_far || t.invalid;
  return t;
}

/// Goal distribution. Orientation as the paper: roll, pitch ~ U[-pi/6, pi/6], yaw ~ U[-pi, pi].
/// Position: the paper does not give its range; the default box is our choice (docs/policy.md).
template <typename Scalar>
struct GoalSamplingParams {
  /// Lower corner of the goal position box in {W} [m].
  Vector3<Scalar> position_min_m{Scalar(-2), Scalar(-2), Scalar(0.5)};
  /// Upper corner of the goal position box in {W} [m], >= position_min_m.
  Vector3<Scalar> position_max_m{Scalar(2), Scalar(2), Scalar(2.5)};
  /// Roll and pitch are drawn from U[-roll_pitch_max_rad, roll_pitch_max_rad] [rad].
  Scalar roll_pitch_max_rad = kPi<Scalar> / Scalar(6);
  /// Yaw is drawn from U[-yaw_max_rad, yaw_max_rad] [rad].
  Scalar yaw_max_rad = kPi<Scalar>;

  /// Finite box with min <= max, finite non-negative angle limits.
  bool valid() const noexcept {
    return position_min_m.allFinite() && position_max_m.allFinite() &&
           (position_min_m.array() <= position_max_m.array()).all() &&
           is_finite(roll_pitch_max_rad) && roll_pitch_max_rad >= Scalar(0) &&
           is_finite(yaw_max_rad) && yaw_max_rad >= Scalar(0);
  }
};

/// One goal drawn by sample_goal(), as position + Euler angles and as a pose.
template <typename Scalar>
struct SampledGoal {
  /// Goal position in {W} [m].
  Vector3<Scalar> p_WG;
  Vector3<Scalar> rpy_rad;  ///< (roll, pitch, yaw), R_WG = Rz(yaw) Ry(pitch) Rx(roll)
  /// Goal pose: goal_from_position_rpy(p_WG, rpy_rad).
  SE3<Scalar> T_WG;
};

/// Draw one goal with a standard uniform random bit generator (e.g. std::mt19937_64). Each
/// component is sampled independently by std::uniform_real_distribution (allocation-free).
template <typename Scalar, typename URNG>
inline SampledGoal<Scalar> sample_goal(const GoalSamplingParams<Scalar>& p, URNG& urng) {
  const auto u = [&urng](Scalar lo, Scalar hi) {
    if (!(hi > lo)) return lo;
    std::uniform_real_distribution<Scalar> d(lo, hi);
    return d(urng);
  };
  SampledGoal<Scalar> g;
  for (int i = 0; i < 3; ++i) g.p_WG(i) = u(p.position_min_m(i), p.position_max_m(i));
  g.rpy_rad(0) = u(-p.roll_pitch_max_rad, p.roll_pitch_max_rad);
  g.rpy_rad(1) = u(-p.roll_pitch_max_rad, p.roll_pitch_max_rad);
  g.rpy_rad(2) = u(-p.yaw_max_rad, p.yaw_max_rad);
  g.T_WG = goal_from_position_rpy(g.p_WG, g.rpy_rad);
  return g;
}

}  // namespace aeromanip
