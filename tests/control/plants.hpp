#pragma once
// Small plants for the closed-loop tests of the inner loops (double precision, independent of
// the controllers' code): a rigid body with a first-order torque lag, unknown inertia and an
// unknown disturbance torque, plus decoupled joints; and a planar two-link arm whose Lagrangian
// dynamics are written out below, so the true lumped term Hbar is known in closed form.
#include <Eigen/Core>
#include <cmath>
#include <functional>

#include "aeromanip/geometry/so3.hpp"

namespace aeromanip_test {

using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;

/// J omega_dot = tau_act - omega x J omega + d(t);  R_dot = R hat(omega);
/// tau_act_dot = (tau_cmd - tau_act) / tau_s (exact ZOH per substep);
/// joints: Mj theta_dd = tau_j + dj(t) (decoupled, unknown Mj and dj).
struct RigidBodyPlant {
  Mat3d J = Vec3d(0.04, 0.04, 0.07).asDiagonal();
  double actuator_tau_s = 0.035;
  Eigen::Vector3d Mj = Eigen::Vector3d(0.04, 0.012, 2e-4);
  std::function<Vec3d(double)> disturbance_B_Nm = [](double) { return Vec3d::Zero(); };
  std::function<Vec3d(double)> joint_disturbance_Nm = [](double) { return Vec3d::Zero(); };

  Mat3d R = Mat3d::Identity();
  Vec3d omega = Vec3d::Zero();
  Vec3d tau_act = Vec3d::Zero();
  Vec3d theta = Vec3d::Zero();
  Vec3d theta_dot = Vec3d::Zero();
  double t = 0;

  Vec3d omega_dot(const Vec3d& w, const Vec3d& tau) const {
    return J.ldlt().solve(tau - w.cross(J * w) + disturbance_B_Nm(t));
  }

  void step(const Vec3d& tau_cmd, const Vec3d& tau_joint, double dt, int substeps) {
    const double h = dt / substeps;
    const double a = actuator_tau_s > 0 ? -std::expm1(-h / actuator_tau_s) : 1.0;
    for (int s = 0; s < substeps; ++s) {
      tau_act += a * (tau_cmd - tau_act);
      // RK4 on omega with the torque held over the substep.
      const Vec3d k1 = omega_dot(omega, tau_act);
      const Vec3d k2 = omega_dot(omega + 0.5 * h * k1, tau_act);
      const Vec3d k3 = omega_dot(omega + 0.5 * h * k2, tau_act);
      const Vec3d k4 = omega_dot(omega + h * k3, tau_act);
      const Vec3d w_next = omega + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      R = R * aeromanip::so3_exp(Vec3d(0.5 * h * (omega + w_next)));
      omega = w_next;
      const Vec3d acc = (tau_joint + joint_disturbance_Nm(t)).cwiseQuotient(Mj);
      theta += h * theta_dot + 0.5 * h * h * acc;
      theta_dot += h * acc;
      t += h;
    }
  }
};

/// Planar two-link arm in a vertical plane (angles from the horizontal, gravity -y), links of
/// mass m_i, length l_i, CoM at lc_i, inertia I_i about the CoM, viscous joint damping b.
/// Lagrangian L = T - V with
///   T = 1/2 m1 lc1^2 q1d^2 + 1/2 I1 q1d^2
///     + 1/2 m2 (l1^2 q1d^2 + lc2^2 (q1d+q2d)^2 + 2 l1 lc2 cos q2 q1d (q1d+q2d))
///     + 1/2 I2 (q1d+q2d)^2,
///   V = m1 g lc1 sin q1 + m2 g (l1 sin q1 + lc2 sin(q1+q2)),
/// gives M(q) q_dd + C(q, q_d) q_d + g(q) + b q_d = tau with
///   M11 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I2,
///   M12 = M21 = m2 (lc2^2 + l1 lc2 cos q2) + I2,   M22 = m2 lc2^2 + I2,
///   C q_d = [-h (2 q1d q2d + q2d^2); h q1d^2],  h = m2 l1 lc2 sin q2,
///   g = [(m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1+q2); m2 lc2 g cos(q1+q2)].
struct TwoLinkPlant {
  double m1 = 0.13, m2 = 0.28, l1 = 0.13, lc1 = 0.078, lc2 = 0.11, I1 = 2.5e-4, I2 = 6e-4;
  double b = 0.05, g = 9.80665;
  Eigen::Vector2d q = Eigen::Vector2d::Zero(), qd = Eigen::Vector2d::Zero();

  Eigen::Matrix2d M(const Eigen::Vector2d& x) const {
    const double c2 = std::cos(x(1));
    Eigen::Matrix2d m;
    m(0, 0) = m1 * lc1 * lc1 + I1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2) + I2;
    m(0, 1) = m(1, 0) = m2 * (lc2 * lc2 + l1 * lc2 * c2) + I2;
    m(1, 1) = m2 * lc2 * lc2 + I2;
    return m;
  }
  /// Everything but M q_dd: Coriolis/centrifugal, gravity, damping.
  Eigen::Vector2d h_terms(const Eigen::Vector2d& x, const Eigen::Vector2d& xd) const {
    const double h = m2 * l1 * lc2 * std::sin(x(1));
    Eigen::Vector2d c(-h * (2 * xd(0) * xd(1) + xd(1) * xd(1)), h * xd(0) * xd(0));
    const double c1 = std::cos(x(0)), c12 = std::cos(x(0) + x(1));
    Eigen::Vector2d gr((m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12);
    return c + gr + b * xd;
  }
  Eigen::Vector2d qdd(const Eigen::Vector2d& x, const Eigen::Vector2d& xd,
                      const Eigen::Vector2d& tau) const {
    return M(x).ldlt().solve(tau - h_terms(x, xd));
  }
  /// True lumped term for a diagonal Mbar: Hbar = (M - Mbar) q_dd + h = tau - Mbar q_dd.
  Eigen::Vector2d lumped(const Eigen::Vector2d& tau, const Eigen::Vector2d& Mbar) const {
    return tau - Mbar.cwiseProduct(qdd(q, qd, tau));
  }
  /// RK4 substep with tau held; returns nothing, updates q, qd.
  void substep(const Eigen::Vector2d& tau, double h) {
    const auto f = [&](const Eigen::Vector2d& x, const Eigen::Vector2d& xd) {
      return qdd(x, xd, tau);
    };
    const Eigen::Vector2d a1 = f(q, qd);
    const Eigen::Vector2d v1 = qd;
    const Eigen::Vector2d a2 = f(q + 0.5 * h * v1, qd + 0.5 * h * a1);
    const Eigen::Vector2d v2 = qd + 0.5 * h * a1;
    const Eigen::Vector2d a3 = f(q + 0.5 * h * v2, qd + 0.5 * h * a2);
    const Eigen::Vector2d v3 = qd + 0.5 * h * a2;
    const Eigen::Vector2d a4 = f(q + h * v3, qd + h * a3);
    const Eigen::Vector2d v4 = qd + h * a3;
    q += h / 6 * (v1 + 2 * v2 + 2 * v3 + v4);
    qd += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
  }
};

}  // namespace aeromanip_test
