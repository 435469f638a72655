#pragma once
// Domain randomisation at every reset, exactly the paper's list (Sec. "Training", domain
// randomization paragraph): payload mass U[0.1, 0.5] kg, manipulator link-length scale U[0.8, 1.2]
// with consistent inertial scaling (ArmModel::scaled: lengths x s, inertias about the CoM x s^2,
// masses kept), motor time constants x U[0.95, 1.05] (one factor per environment, applied to the
// spin-up and spin-down constants of all four rotors), joint stiffness x U[0.5, 1.5] and joint
// damping x U[0.9, 1.1] (independently per joint), and randomised initial pose and velocity (the
// paper gives no ranges for these; ours are parameters, defaults in docs/simulation.md).
// Every draw comes from sim::Rng seeded by the reset seed, so reset(seed) replays bit for bit.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/sim/random.hpp"
#include "aeromanip/sim/state.hpp"

namespace aeromanip {
namespace sim {

/// A closed interval [lo, hi] to draw uniformly from.
template <typename Scalar>
struct Range {
  Scalar lo;  ///< lower bound
  Scalar hi;  ///< upper bound (>= lo)
  /// Both finite and lo <= hi.
  bool valid() const { return is_finite(lo) && is_finite(hi) && lo <= hi; }
};

/// What reset(seed) randomises, and over which ranges (see the header comment).
template <typename Scalar>
struct RandomizationParams {
  bool enabled = true;           ///< false: nominal model and state
  bool payload_at_reset = true;  ///< reset with a payload in the gripper (mass drawn below)
  Range<Scalar> payload_mass_kg{Scalar(0.1), Scalar(0.5)};  ///< payload mass
  Range<Scalar> link_length_scale{Scalar(0.8),
                                  Scalar(1.2)};  ///< factor on the arm lengths (ArmModel::scaled)
  Range<Scalar> motor_tau_scale{Scalar(0.95),
                                Scalar(1.05)};  ///< factor on both motor time constants
  Range<Scalar> joint_stiffness_scale{Scalar(0.5), Scalar(1.5)};  ///< factor per joint
  Range<Scalar> joint_damping_scale{Scalar(0.9), Scalar(1.1)};    ///< factor per joint
  // Initial state (not specified by the paper).
  Vector3<Scalar> position_half_range_m =
      Vector3<Scalar>(Scalar(1), Scalar(1), Scalar(0.5));  ///< initial position spread per axis
  Vector3<Scalar> position_centre_m =
      Vector3<Scalar>(Scalar(0), Scalar(0), Scalar(1.5));  ///< initial position centre in {W}
  Scalar roll_pitch_half_range_rad = Scalar(0.3);          ///< initial roll and pitch spread
  Scalar yaw_half_range_rad = kPi<Scalar>;                 ///< initial yaw spread
  Scalar velocity_half_range_m_s = Scalar(0.5);            ///< initial v_WB spread per axis
  Scalar rate_half_range_rad_s = Scalar(0.5);              ///< initial omega_B spread per axis
  Scalar joint_range_fraction = Scalar(0.5);  ///< q drawn in this fraction of each joint range
  Scalar joint_rate_half_range_rad_s = Scalar(0.5);  ///< initial joint-rate spread

  /// nullptr when usable, otherwise a message naming the first problem found.
  const char* validate() const {
    if (!payload_mass_kg.valid() || !(payload_mass_kg.lo >= Scalar(0)))
      return "randomization: payload mass range invalid";
    if (!link_length_scale.valid() || !(link_length_scale.lo > Scalar(0)))
      return "randomization: link length scale range invalid";
    if (!motor_tau_scale.valid() || !(motor_tau_scale.lo > Scalar(0)))
      return "randomization: motor time constant scale range invalid";
    if (!joint_stiffness_scale.valid() || !(joint_stiffness_scale.lo >= Scalar(0)))
      return "randomization: joint stiffness scale range invalid";
    if (!joint_damping_scale.valid() || !(joint_damping_scale.lo >= Scalar(0)))
      return "randomization: joint damping scale range invalid";
    if (!position_half_range_m.allFinite() || !position_centre_m.allFinite() ||
        !is_finite(roll_pitch_half_range_rad) || !is_finite(yaw_half_range_rad) ||
        !is_finite(velocity_half_range_m_s) || !is_finite(rate_half_range_rad_s) ||
        !is_finite(joint_range_fraction) || !is_finite(joint_rate_half_range_rad_s) ||
        !(joint_range_fraction >= Scalar(0) && joint_range_fraction <= Scalar(1)))
      return "randomization: initial-state ranges invalid";
    return nullptr;
  }
};

/// One draw of everything that is randomised.
template <typename Scalar, int N>
struct RandomizationSample {
  bool payload_attached = false;         ///< payload in the gripper at reset
  Scalar payload_mass_kg = Scalar(0);    ///< drawn payload mass
  Scalar link_length_scale = Scalar(1);  ///< drawn arm length factor
  Scalar motor_tau_scale = Scalar(1);    ///< drawn motor time-constant factor
  std::array<Scalar, static_cast<std::size_t>(N)>
      stiffness_scale;  ///< drawn stiffness factor per joint
  std::array<Scalar, static_cast<std::size_t>(N)>
      damping_scale;              ///< drawn damping factor per joint
  PlantState<Scalar, N> initial;  ///< drawn initial state
};

/// Draw a sample. joint lower/upper limits give the initial joint range (after scaling: limits
/// are angles, unaffected by length scale). With enabled = false everything is nominal and the
/// state is the range centre at rest.
template <typename Scalar, int N>
inline RandomizationSample<Scalar, N> sample_randomization(
    const RandomizationParams<Scalar>& r,
    const std::array<Scalar, static_cast<std::size_t>(N)>& lower,
    const std::array<Scalar, static_cast<std::size_t>(N)>& upper, Rng& rng) {
  RandomizationSample<Scalar, N> s;
  s.stiffness_scale.fill(Scalar(1));
  s.damping_scale.fill(Scalar(1));
  s.initial.p_WB = r.position_centre_m;
  if (!r.enabled) return s;
  const auto u = [&rng](const Range<Scalar>& g) { return rng.uniform(g.lo, g.hi); };
  const auto sym = [&rng](Scalar h) { return rng.uniform(-h, h); };
  s.payload_attached = r.payload_at_reset;
  s.payload_mass_kg = u(r.payload_mass_kg);
  s.link_length_scale = u(r.link_length_scale);
  s.motor_tau_scale = u(r.motor_tau_scale);
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
    s.stiffness_scale[i] = u(r.joint_stiffness_scale);
    s.damping_scale[i] = u(r.joint_damping_scale);
  }
  auto& x = s.initial;
  for (int k = 0; k < 3; ++k) x.p_WB(k) = r.position_centre_m(k) + sym(r.position_half_range_m(k));
  const Scalar roll = sym(r.roll_pitch_half_range_rad);
  const Scalar pitch = sym(r.roll_pitch_half_range_rad);
  const Scalar yaw = sym(r.yaw_half_range_rad);
  x.q_WB = Quaternion<Scalar>(Eigen::AngleAxis<Scalar>(yaw, Vector3<Scalar>::UnitZ()) *
                              Eigen::AngleAxis<Scalar>(pitch, Vector3<Scalar>::UnitY()) *
                              Eigen::AngleAxis<Scalar>(roll, Vector3<Scalar>::UnitX()));
  for (int k = 0; k < 3; ++k) x.v_WB(k) = sym(r.velocity_half_range_m_s);
  for (int k = 0; k < 3; ++k) x.omega_B(k) = sym(r.rate_half_range_rad_s);
  for (int i = 0; i < N; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Scalar mid = Scalar(0.5) * (lower[k] + upper[k]);
    const Scalar half = Scalar(0.5) * (upper[k] - lower[k]) * r.joint_range_fraction;
    x.q(i) = mid + sym(half);
    x.q_dot(i) = sym(r.joint_rate_half_range_rad_s);
  }
  return s;
}

}  // namespace sim
}  // namespace aeromanip
