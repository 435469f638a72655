#pragma once
// The figure-eight path parametrised by arc length, so that a goal moving at constant speed v
// is at position(v t). Two lemniscates, with u in [0, 2 pi) and unit-amplitude shape functions:
//   Gerono     f(u) = (sin u, sin u cos u / (1/2))          crossing at u = 0 (the start)
//   Bernoulli  f(u) = (sin u, sin u cos u * 2 sqrt 2) / (1 + cos^2 u)
//                                                         crossing at u = 0 (the start)
// (the Bernoulli form is the classic cos/(1 + sin^2) one shifted by a quarter turn so that both
// start at the crossing point heading into the first lobe). In the path plane the point is
// (half_width f_x, half_height f_y): horizontal = world x-y at the centre's height, vertical =
// world x-z; the long axis is then turned by heading about world z.
// Arc length: s(u) is tabulated on a fine grid (5-point Gauss-Legendre per cell); u(s) is the
// cubic Hermite interpolant of the inverse (slopes 1/|r'(u)|) followed by one Newton step on
// the exact s(u), which leaves |s(u(s)) - s| below 1e-9 of the lap length.
// App side: allocates the table at construction.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "scenario.hpp"

namespace figure_eight {

class Lemniscate {
 public:
  explicit Lemniscate(const TrajectorySpec& t, int cells = 2048) : t_(t) {
    const double heading = t.heading_deg * kPi / 180.0;
    R_ = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    u_.resize(static_cast<std::size_t>(cells) + 1);
    s_.resize(u_.size());
    for (int k = 0; k <= cells; ++k) {
      u_[static_cast<std::size_t>(k)] = 2.0 * kPi * k / cells;
      s_[static_cast<std::size_t>(k)] =
          k == 0 ? 0.0
                 : s_[static_cast<std::size_t>(k - 1)] +
                       arc(u_[static_cast<std::size_t>(k - 1)], u_[static_cast<std::size_t>(k)]);
    }
    lap_m_ = s_.back();
  }

  /// One lap's length [m].
  double lap_length_m() const { return lap_m_; }
  /// All laps [m].
  double total_length_m() const { return lap_m_ * t_.laps; }

  /// Point at arc length s [m] from the start (any s: laps repeat; clamped to >= 0).
  Eigen::Vector3d position(double s) const { return point(parameter(s)); }
  /// Unit tangent at arc length s.
  Eigen::Vector3d tangent(double s) const { return derivative(parameter(s)).normalized(); }
  /// Curvature vector d^2 r / ds^2 at arc length s (kappa times the unit normal; a point moving
  /// along the path at speed v has the acceleration v^2 times this).
  Eigen::Vector3d curvature_vector(double s) const {
    const double u = parameter(s);
    const Eigen::Vector3d d1 = derivative(u);
    const Eigen::Vector3d d2 = second_derivative(u);
    const double n2 = d1.squaredNorm();
    return (d2 - d2.dot(d1) / n2 * d1) / n2;
  }

  /// The curve parameter u of arc length s (reduced to one lap).
  double parameter(double s) const {
    s = std::max(0.0, s);
    const double laps = std::floor(s / lap_m_);
    double r = s - laps * lap_m_;
    if (r >= lap_m_) r = 0.0;
    const auto it = std::upper_bound(s_.begin(), s_.end(), r);
    std::size_t k = static_cast<std::size_t>(std::distance(s_.begin(), it));
    k = std::min(std::max<std::size_t>(k, 1), s_.size() - 1) - 1;
    const double s0 = s_[k], s1 = s_[k + 1], h = s1 - s0;
    const double u0 = u_[k], u1 = u_[k + 1];
    const double m0 = 1.0 / speed(u0), m1 = 1.0 / speed(u1);
    const double x = (r - s0) / h, x2 = x * x, x3 = x2 * x;
    double u = (2 * x3 - 3 * x2 + 1) * u0 + (x3 - 2 * x2 + x) * h * m0 + (-2 * x3 + 3 * x2) * u1 +
               (x3 - x2) * h * m1;
    u -= (s0 + arc(u0, u) - r) / speed(u);  // one Newton step on the exact arc length
    return u + 2.0 * kPi * laps;
  }

  /// The curve at parameter u.
  Eigen::Vector3d point(double u) const {
    const Eigen::Vector2d f = shape(u);
    return t_.centre_m + R_ * in_plane(t_.half_width_m * f.x(), t_.half_height_m * f.y());
  }
  /// dr/du.
  Eigen::Vector3d derivative(double u) const {
    const Eigen::Vector2d d = shape_derivative(u);
    return R_ * in_plane(t_.half_width_m * d.x(), t_.half_height_m * d.y());
  }
  /// d^2 r / du^2 (a central difference of dr/du: step 1e-5, truncation about 1e-11 relative).
  Eigen::Vector3d second_derivative(double u) const {
    const double h = 1e-5;
    return (derivative(u + h) - derivative(u - h)) / (2.0 * h);
  }

 private:
  static constexpr double kPi = 3.14159265358979323846;

  Eigen::Vector3d in_plane(double a, double b) const {
    return t_.plane == Plane::kHorizontal ? Eigen::Vector3d(a, b, 0) : Eigen::Vector3d(a, 0, b);
  }
  Eigen::Vector2d shape(double u) const {
    const double su = std::sin(u), cu = std::cos(u);
    if (t_.shape == Shape::kGerono) return {su, 2.0 * su * cu};
    const double d = 1.0 + cu * cu;
    return {su / d, 2.0 * std::sqrt(2.0) * su * cu / d};
  }
  Eigen::Vector2d shape_derivative(double u) const {
    const double su = std::sin(u), cu = std::cos(u);
    if (t_.shape == Shape::kGerono) return {cu, 2.0 * (cu * cu - su * su)};
    const double d = 1.0 + cu * cu, dd = -2.0 * cu * su;
    const double gx = su, gxd = cu;
    const double gy = su * cu, gyd = cu * cu - su * su;
    return {(gxd * d - gx * dd) / (d * d), 2.0 * std::sqrt(2.0) * (gyd * d - gy * dd) / (d * d)};
  }
  double speed(double u) const { return derivative(u).norm(); }
  /// Arc length from a to b (5-point Gauss-Legendre).
  double arc(double a, double b) const {
    static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                0.9061798459386640};
    static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                0.2369268850561891, 0.2369268850561891};
    const double c = 0.5 * (a + b), h = 0.5 * (b - a);
    double sum = 0;
    for (int i = 0; i < 5; ++i) sum += w[i] * speed(c + h * x[i]);
    return h * sum;
  }

  TrajectorySpec t_;
  Eigen::Matrix3d R_;
  std::vector<double> u_, s_;
  double lap_m_ = 0;
};

/// How far along the path the goal is at the time tau since it started moving (the scenario's
/// trajectory.speed_ramp_s): with ramp_s = 0 it moves at the nominal speed v from the start,
/// s = v tau (its speed steps from 0 to v); with ramp_s = T > 0 its speed rises from 0 to v as
/// the smooth step v (3 x^2 - 2 x^3), x = tau / T (tangential acceleration 6 v / T (x - x^2):
/// zero at both ends, at most 1.5 v / T), so s = v T (x^3 - x^4 / 2) during the ramp and
/// s = v (tau - T / 2) after it. Before the start (tau <= 0) the arc length is v tau: a point on
/// the path's extension that callers treat as the start (at rest).
struct SpeedProfile {
  double v = 0.5;       ///< nominal speed [m/s], > 0
  double ramp_s = 0.0;  ///< T [s], >= 0

  /// s(tau) [m] (not clamped at the path's end).
  double arc_length(double tau) const {
    if (tau <= 0.0 || ramp_s == 0.0) return v * tau;
    if (tau >= ramp_s) return v * (tau - 0.5 * ramp_s);
    const double x = tau / ramp_s;
    return v * ramp_s * x * x * x * (1.0 - 0.5 * x);
  }
  /// ds/dtau [m/s]: 0 before the start.
  double speed(double tau) const {
    if (tau <= 0.0) return 0.0;
    if (ramp_s == 0.0 || tau >= ramp_s) return v;
    const double x = tau / ramp_s;
    return v * x * x * (3.0 - 2.0 * x);
  }
  /// d^2s/dtau^2 [m/s^2] (the tangential acceleration): nonzero only during the ramp.
  double acceleration(double tau) const {
    if (tau <= 0.0 || ramp_s == 0.0 || tau >= ramp_s) return 0.0;
    const double x = tau / ramp_s;
    return 6.0 * v / ramp_s * x * (1.0 - x);
  }
  /// The time since the start at which the goal passes `fraction` of a path of `length` m
  /// (fraction x length / v with no ramp; else the inverse of arc_length(), to 1e-12 s).
  double passing_time(double fraction, double length) const {
    if (ramp_s == 0.0) return fraction * (length / v);
    const double s = fraction * length;
    const double s_ramp = 0.5 * v * ramp_s;  // the arc length the ramp covers
    if (s >= s_ramp) return s / v + 0.5 * ramp_s;
    if (s <= 0.0) return 0.0;
    double lo = 0.0, hi = ramp_s;  // arc_length() increases on [0, T]: bisection
    for (int i = 0; i < 100 && hi - lo > 1e-12; ++i) {
      const double mid = 0.5 * (lo + hi);
      (arc_length(mid) < s ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  /// The time the goal takes from the start to the end of a path of `length` m.
  double duration(double length) const { return passing_time(1.0, length); }
};

/// The goal motion a controller's goal-motion frame is handed when the goal is at the time tau
/// since it started moving along the path with the speed profile `speed`: the velocity
/// speed(tau) t(s(tau)) and the acceleration speed^2 kappa + acceleration t, both at the time
/// tau + acceleration_preview_s (the path's acceleration that far ahead in time; with no ramp,
/// v^2 kappa(s + v acceleration_preview_s)). Each is zero where its arc length is off the path
/// (the goal at rest before it starts and after it stops).
struct PathGoalMotion {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< [m/s], {W}
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< [m/s^2], {W}
};
inline PathGoalMotion path_goal_motion(const Lemniscate& path, const SpeedProfile& speed,
                                       double tau, double acceleration_preview_s) {
  PathGoalMotion m;
  const double length = path.total_length_m();
  const double s = speed.arc_length(tau);
  if (s > 0.0 && s < length) m.velocity = speed.speed(tau) * path.tangent(s);
  const double tau_acc = tau + acceleration_preview_s;
  const double s_acc =
      speed.ramp_s == 0.0 ? s + speed.v * acceleration_preview_s : speed.arc_length(tau_acc);
  if (s_acc > 0.0 && s_acc < length) {
    const double u = speed.speed(tau_acc);
    m.acceleration = u * u * path.curvature_vector(s_acc);
    if (speed.ramp_s > 0.0) m.acceleration += speed.acceleration(tau_acc) * path.tangent(s_acc);
  }
  return m;
}

}  // namespace figure_eight
