#pragma once
// The single tuning procedure of the three inner loops (docs/inner_loop.md) and the platform
// quantities it needs: nominal diagonal inertias of eta = [roll, pitch, yaw, theta] (the paper's
// "nominal diagonal mass/inertia terms" for Mbar) and the body-torque limits the quad-X can
// deliver about hover. Set-up time code (forward kinematics inside); the flight path only reads
// the numbers it produces.
//
// Conventions: {B} FLU; eta = [roll, pitch, yaw, theta_1..theta_N] (ZYX Euler angles).

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/geometry/symmetric_eigen.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/inertia.hpp"
#include "aeromanip/kinematics/platform.hpp"

namespace aeromanip {

/// The single tuning procedure for all three inner loops (docs/inner_loop.md): each axis is
/// given the closed-loop error dynamics e_dd + 2 zeta wn e_d + wn^2 e = 0 on its NOMINAL model,
/// i.e. Kp = wn^2 [1/s^2], Kd = 2 zeta wn [1/s]. The estimator controller and INDI use Kp/Kd
/// directly; the cascaded PID realises the same poles with an attitude P of Kp/Kd and a rate
/// P of Kd (times the nominal inertia). Filters: the same cutoff on every acceleration path.
template <typename Scalar>
struct InnerLoopTuning {
  Scalar wn_roll_pitch_rad_s = Scalar(10);  ///< Paparazzi iris_indi: Kp 100, Kd 14
  Scalar wn_yaw_rad_s = Scalar(5);          ///< yaw is torque-poor on a quad (kappa * T)
  Scalar wn_joint_rad_s = Scalar(12);       ///< below the XM430 servo loop (~20 Hz)
  /// Damping ratio of every axis, > 0.
  Scalar zeta = Scalar(0.7);
  Scalar accel_cutoff_Hz = Scalar(8);     ///< Paparazzi INDI default FILT_CUTOFF (docs)
  Scalar dt_s = Scalar(1) / Scalar(300);  ///< inner-loop period (paper: 300 Hz)

  /// nullptr when valid, otherwise what is wrong.
  const char* validate() const {
    const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
    if (!pos(wn_roll_pitch_rad_s) || !pos(wn_yaw_rad_s) || !pos(wn_joint_rad_s))
      return "tuning: natural frequencies must be positive and finite";
    if (!pos(zeta)) return "tuning: zeta must be positive and finite";
    if (!pos(dt_s)) return "tuning: dt_s must be positive and finite";
    if (!is_finite(accel_cutoff_Hz) || !(accel_cutoff_Hz >= Scalar(0)) ||
        !(accel_cutoff_Hz < Scalar(0.5) / dt_s))
      return "tuning: accel_cutoff_Hz must be in [0, Nyquist of dt_s)";
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }
  /// Natural frequency of coordinate i of eta = [roll, pitch, yaw, theta].
  Scalar wn(int i) const {
    return i < 2 ? wn_roll_pitch_rad_s : (i == 2 ? wn_yaw_rad_s : wn_joint_rad_s);
  }
  /// Proportional gain Kp = wn^2 [1/s^2] of coordinate i of eta.
  Scalar kp(int i) const { return wn(i) * wn(i); }
  /// Derivative gain Kd = 2 zeta wn [1/s] of coordinate i of eta.
  Scalar kd(int i) const { return Scalar(2) * zeta * wn(i); }
};

/// Nominal diagonal inertias [kg m^2] of eta = [roll, pitch, yaw, theta] for a platform at
/// q = q0 (default 0), the paper's "nominal diagonal mass/inertia terms" for Mbar:
///  - base axes: base inertia plus every arm link's inertia about the base origin (parallel
///    axis theorem, the combined-CoM shift neglected: it is part of the lumped uncertainty);
///  - joint i: the composite inertia of links i..N about joint axis i with the base fixed.
template <typename Scalar, int N>
inline Eigen::Matrix<Scalar, 3 + N, 1> nominal_inertia_diagonal(
    const PlatformParams<Scalar, N>& p,
    const Eigen::Matrix<Scalar, N, 1>& q0 = Eigen::Matrix<Scalar, N, 1>::Zero()) {
  Eigen::Matrix<Scalar, 3 + N, 1> m;
  const auto f = forward_kinematics(p.arm, SE3<Scalar>(), q0);
  Matrix3<Scalar> J = p.base.inertia_kgm2;
  for (int j = 0; j < N; ++j) {
    const auto& link = p.arm.joints[static_cast<std::size_t>(j)].link;
    const auto& T = f.T_W_link[static_cast<std::size_t>(j)];
    const Vector3<Scalar> c = T.rotation() * link.com_m + T.translation();
    J += rotate_inertia(T.rotation(), link.inertia_com_kgm2) + parallel_axis_term(link.mass_kg, c);
  }
  m.template head<3>() = J.diagonal();
  for (int i = 0; i < N; ++i) {
    const Vector3<Scalar>& a = f.axis_W[static_cast<std::size_t>(i)];
    const Vector3<Scalar> o = f.T_W_link[static_cast<std::size_t>(i)].translation();
    Scalar Ii = Scalar(0);
    for (int j = i; j < N; ++j) {
      const auto& link = p.arm.joints[static_cast<std::size_t>(j)].link;
      const auto& T = f.T_W_link[static_cast<std::size_t>(j)];
      const Vector3<Scalar> r = T.rotation() * link.com_m + T.translation() - o;
      const Vector3<Scalar> r_perp = r - a * a.dot(r);
      Ii += a.dot(T.rotation() * link.inertia_com_kgm2 * T.rotation().transpose() * a) +
            link.mass_kg * r_perp.squaredNorm();
    }
    m(3 + i) = Ii;
  }
  return m;
}

/// The coupled inertia seen by the inner loop's coordinates [omega, theta_dot] (3 + N) of a free
/// flying platform at rest with a level base and joint angles q: the full floating-base mass
/// matrix M(q) over u = [v_B, omega_B, theta_dot] (composite of the base, the arm links and an
/// optional point-like payload sphere at the gripper centre; {B} axes, origin at the base CoM),
/// with the translational coordinates eliminated (Schur complement M_rr - M_rt M_tt^-1 M_tr),
/// because the inner loop does not hold the base's position: a torque also accelerates the base
/// linearly. Near hover the Euler rates equal the body rates, so this is the M_eta of the
/// paper's eq. dyn_true at that configuration. Set-up time code (tests check it against the
/// plant's CRBA).
template <typename Scalar, int N>
inline Eigen::Matrix<Scalar, 3 + N, 3 + N> coupled_rotational_inertia(
    const PlatformParams<Scalar, N>& p, const Eigen::Matrix<Scalar, N, 1>& q,
    Scalar payload_mass_kg = Scalar(0), Scalar payload_radius_m = Scalar(0.03)) {
  constexpr int K = 6 + N;
  using MatrixK = Eigen::Matrix<Scalar, K, K>;
  MatrixK M = MatrixK::Zero();
  const auto f = forward_kinematics(p.arm, SE3<Scalar>(), q);
  const auto add_body = [&](Scalar m, const Vector3<Scalar>& c, const Matrix3<Scalar>& I_c,
                            int last_joint) {
    Eigen::Matrix<Scalar, 3, K> Jv = Eigen::Matrix<Scalar, 3, K>::Zero();
    Eigen::Matrix<Scalar, 3, K> Jw = Eigen::Matrix<Scalar, 3, K>::Zero();
    Jv.template block<3, 3>(0, 0).setIdentity();
    Jv.template block<3, 3>(0, 3) = -hat(c);
    Jw.template block<3, 3>(0, 3).setIdentity();
    for (int i = 0; i <= last_joint; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const Vector3<Scalar>& a = f.axis_W[k];
      Jv.col(6 + i) = a.cross(c - f.T_W_link[k].translation());
      Jw.col(6 + i) = a;
    }
    M += m * Jv.transpose() * Jv + Jw.transpose() * I_c * Jw;
  };
  add_body(p.base.mass_kg, Vector3<Scalar>::Zero(), p.base.inertia_kgm2, -1);
  for (int j = 0; j < N; ++j) {
    const auto& link = p.arm.joints[static_cast<std::size_t>(j)].link;
    const auto& T = f.T_W_link[static_cast<std::size_t>(j)];
    add_body(link.mass_kg, T.rotation() * link.com_m + T.translation(),
             T.rotation() * link.inertia_com_kgm2 * T.rotation().transpose(), j);
  }
  if (payload_mass_kg > Scalar(0)) {
    const Scalar i = Scalar(0.4) * payload_mass_kg * payload_radius_m * payload_radius_m;
    add_body(payload_mass_kg, f.T_WE.translation(), i * Matrix3<Scalar>::Identity(), N - 1);
  }
  const Matrix3<Scalar> Mtt = M.template topLeftCorner<3, 3>();
  const Eigen::Matrix<Scalar, 3, 3 + N> Mtr = M.template topRightCorner<3, 3 + N>();
  const Eigen::Matrix<Scalar, 3 + N, 3 + N> Mrr = M.template bottomRightCorner<3 + N, 3 + N>();
  return Mrr - Mtr.transpose() * Mtt.inverse() * Mtr;
}

/// The inertia each coordinate of [omega, theta_dot] shows when a torque acts on it alone and
/// every other coordinate is free: 1 / (M^-1)_ii of coupled_rotational_inertia(). With Mbar
/// = scale x this, the diagonal of Mbar^1/2 M^-1 Mbar^1/2 is `scale`, so the coupling alone
/// decides how far lambda_max(M^-1 Mbar) exceeds it (check_mbar_stability_coupled).
template <typename Scalar, int N>
inline Eigen::Matrix<Scalar, 3 + N, 1> free_axis_inertia(
    const Eigen::Matrix<Scalar, 3 + N, 3 + N>& M_coupled) {
  const Eigen::Matrix<Scalar, 3 + N, 3 + N> Minv = M_coupled.inverse();
  return Minv.diagonal().cwiseInverse();
}

/// The range of plants and configurations an incremental inner loop (delay-based estimator,
/// INDI) must stay stable over. Defaults: the paper's domain randomisation (link-length scale
/// 0.8-1.2, payload up to 0.5 kg) and every joint angle inside the arm's limits.
template <typename Scalar>
struct IncrementalDesignRange {
  /// Smallest scale of the arm's link lengths (ArmModel::scaled()), > 0.
  Scalar link_scale_lo = Scalar(0.8);
  /// Largest link-length scale, >= link_scale_lo (the grid also takes the midpoint).
  Scalar link_scale_hi = Scalar(1.2);
  /// Lightest payload at the gripper [kg], >= 0.
  Scalar payload_lo_kg = Scalar(0);
  /// Heaviest payload at the gripper [kg], >= payload_lo_kg.
  Scalar payload_hi_kg = Scalar(0.5);
  /// Radius of the payload, modelled as a solid sphere at the gripper centre [m].
  Scalar payload_radius_m = Scalar(0.03);
  int joint_samples = 7;  ///< grid points per joint across its limits
  /// lambda_max(M^-1 Mbar) allowed over the range (< 2 for stability; 1 = dead-beat fastest mode)
  Scalar lambda_max_target = Scalar(1.5);

  /// nullptr when valid, otherwise what is wrong (payload_radius_m is not checked).
  const char* validate() const {
    if (!is_finite(link_scale_lo) || !(link_scale_lo > Scalar(0)) ||
        !(link_scale_hi >= link_scale_lo))
      return "incremental design range: link scale range invalid";
    if (!is_finite(payload_lo_kg) || !(payload_lo_kg >= Scalar(0)) ||
        !(payload_hi_kg >= payload_lo_kg))
      return "incremental design range: payload range invalid";
    if (joint_samples < 2 || joint_samples > 64) return "incremental design range: joint_samples";
    if (!is_finite(lambda_max_target) || !(lambda_max_target > Scalar(0)) ||
        !(lambda_max_target < Scalar(2)))
      return "incremental design range: lambda_max_target must be in (0, 2)";
    return nullptr;
  }
};

/// Result of the incremental inertia design: the diagonal Mbar and the eigenvalue range of
/// M^-1 Mbar it achieves over the design range.
template <typename Scalar, int N>
struct IncrementalInertiaDesign {
  /// Diagonal inertia [kg m^2] over eta = [roll, pitch, yaw, theta] (base axes, then joints).
  Eigen::Matrix<Scalar, 3 + N, 1> Mbar;
  /// Smallest eigenvalue of M^-1 Mbar over the design range (> 0 for a stable estimate).
  Scalar lambda_min;
  Scalar lambda_max;  ///< <= target (to the grid's resolution)
};

/// Mbar for the delay-based estimator (and J for INDI, its first three entries) that keeps the
/// estimate stable over the whole design range: the delay-based estimate converges iff the
/// eigenvalues of M^-1 Mbar lie in (0, 2) (check_mbar_stability_coupled), where M is the
/// coupled inertia of coupled_rotational_inertia(). Procedure (docs/inner_loop.md):
///   1. Mbar_i = min over the range of free_axis_inertia()_i (per axis, so the diagonal of
///      Mbar^1/2 M^-1 Mbar^1/2 is <= 1 everywhere);
///   2. the coupling pushes lambda_max above 1 (arm hanging down: base pitch, shoulder and elbow
///      move together); the JOINT entries are scaled down by the largest factor in (0, 1] that
///      brings lambda_max to the target (bisection), keeping the base axes at full inertia, which
///      the attitude loop's bandwidth needs; only if that cannot reach the target are all
///      entries scaled.
/// The grid covers link scales {lo, mid, hi}, payloads {lo, hi} and joint_samples^N joint
/// configurations. Set-up time code (a few thousand 9x9 mass matrices per pass), no heap.
template <typename Scalar, int N>
inline IncrementalInertiaDesign<Scalar, N> design_incremental_inertia(
    const PlatformParams<Scalar, N>& p,
    const IncrementalDesignRange<Scalar>& r = IncrementalDesignRange<Scalar>()) {
  using Vector = Eigen::Matrix<Scalar, 3 + N, 1>;
  using Matrix = Eigen::Matrix<Scalar, 3 + N, 3 + N>;
  const Scalar scales[3] = {r.link_scale_lo, Scalar(0.5) * (r.link_scale_lo + r.link_scale_hi),
                            r.link_scale_hi};
  const Scalar payloads[2] = {r.payload_lo_kg, r.payload_hi_kg};
  long configs = 1;
  for (int i = 0; i < N; ++i) configs *= r.joint_samples;
  const auto visit = [&](auto&& fn) {
    for (Scalar sc : scales) {
      PlatformParams<Scalar, N> ps = p;
      ps.arm = p.arm.scaled(sc);
      for (Scalar m : payloads) {
        for (long c = 0; c < configs; ++c) {
          Eigen::Matrix<Scalar, N, 1> q;
          long rest = c;
          for (int i = 0; i < N; ++i) {
            const auto& j = p.arm.joints[static_cast<std::size_t>(i)];
            const long k = rest % r.joint_samples;
            rest /= r.joint_samples;
            q(i) =
                j.lower_rad + (j.upper_rad - j.lower_rad) * Scalar(k) / Scalar(r.joint_samples - 1);
          }
          fn(coupled_rotational_inertia(ps, q, m, r.payload_radius_m));
        }
      }
    }
  };
  Vector Mfree = Vector::Constant(std::numeric_limits<Scalar>::infinity());
  visit([&](const Matrix& M) { Mfree = Mfree.cwiseMin(free_axis_inertia<Scalar, N>(M)); });
  const auto lambda_range = [&](const Vector& D, Scalar* lo, Scalar* hi) {
    *lo = std::numeric_limits<Scalar>::infinity();
    *hi = Scalar(0);
    const Vector s = D.cwiseSqrt();
    visit([&](const Matrix& M) {
      const Matrix A = s.asDiagonal() * M.inverse() * s.asDiagonal();
      const Vector ev = symmetric_eigenvalues<Scalar, 3 + N>(A);
      *lo = std::min(*lo, ev(0));
      *hi = std::max(*hi, ev(3 + N - 1));
    });
  };
  const auto with_joint_scale = [&](Scalar k) {
    Vector D = Mfree;
    D.template tail<N>() *= k;
    return D;
  };
  Scalar lo, hi;
  lambda_range(Mfree, &lo, &hi);
  Vector Mbar = Mfree;
  if (hi > r.lambda_max_target) {
    Scalar k_ok = Scalar(0), k_bad = Scalar(1);
    const Scalar k_min = Scalar(1e-3);
    Scalar lo_k, hi_k;
    lambda_range(with_joint_scale(k_min), &lo_k, &hi_k);
    if (hi_k <= r.lambda_max_target) {
      k_ok = k_min;
      for (int it = 0; it < 12; ++it) {
        const Scalar k = Scalar(0.5) * (k_ok + k_bad);
        lambda_range(with_joint_scale(k), &lo_k, &hi_k);
        if (hi_k <= r.lambda_max_target)
          k_ok = k;
        else
          k_bad = k;
      }
      Mbar = with_joint_scale(k_ok);
    } else {
      Mbar = Mfree * (r.lambda_max_target / hi);
    }
    lambda_range(Mbar, &lo, &hi);
  }
  return {Mbar, lo, hi};
}

/// Body-torque limits [N m] the default quad-X can deliver about hover with margin: roll/pitch
/// 4*d*min(headroom) ~ 4.7 N m, yaw 4*kappa*min(headroom) ~ 0.49 N m (docs/inner_loop.md);
/// we keep ~15 % for the collective.
template <typename Scalar, int N>
inline Vector3<Scalar> default_body_torque_limit(const PlatformParams<Scalar, N>& p) {
  using std::min;
  using std::sqrt;
  const Scalar hover = p.total_mass_kg() * kGravity<Scalar> / Scalar(4);
  const Scalar headroom = min(p.rotor.thrust_max_N - hover, hover - p.rotor.thrust_min_N);
  const Scalar d = p.base.arm_length_m / sqrt(Scalar(2));
  const Scalar k = Scalar(0.85) * Scalar(4) * headroom;
  return Vector3<Scalar>(k * d, k * d, k * p.rotor.kappa_m);
}

}  // namespace aeromanip
