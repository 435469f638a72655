#pragma once
// Quad-X control allocation: wrench [T, tau_x, tau_y, tau_z] (collective thrust [N], body
// torques [N m] in {B}, FLU) <-> four rotor thrusts [N], with saturation priorities.
//
// Effectiveness (rotor i at r_i = (x_i, y_i, z_i) in {B}, thrust T_i e_z, yaw sign s_i):
//   T = sum T_i,  tau_x = sum y_i T_i,  tau_y = -sum x_i T_i,  tau_z = sum s_i kappa T_i,
// i.e. w = B t with B 4x4 built from PlatformParams (PX4 numbering 0 FR, 1 RL, 2 FL, 3 RR;
// kinematics/platform.hpp). The mixer uses the exact inverse of B (computed once, at
// construction; B must be invertible: valid()). wrench_from_thrusts() is the forward map.
//
// Saturation (thrusts limited to [thrust_min_N, thrust_max_N] per rotor): when the exact
// inverse is feasible it is returned; otherwise, in priority order:
//   1. roll/pitch torque: if their rotor spread alone exceeds the thrust range, both are scaled
//      by the same factor (direction of the tilt torque kept; rp_reduced);
//   2. collective: kept when roll/pitch fit around it, otherwise shifted by the smallest amount
//      that makes them fit (collective_shifted) - attitude authority before altitude, as PX4;
//   3. yaw: the largest fraction in [0, 1] of the yaw torque that fits is applied (yaw_reduced).
// So whenever [T, tau_x, tau_y] alone is feasible it is reproduced exactly and only yaw gives.
// Bad input (non-finite wrench): the last good thrusts are held and valid = false.
// No heap, no exceptions.

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <limits>

#include "aeromanip/core/config.hpp"
#include "aeromanip/kinematics/platform.hpp"

namespace aeromanip {

/// Rotor geometry and thrust range of the mixer. Default-constructed Params are deliberately
/// INVALID (rotor positions NaN): build them with allocator_params_from_platform().
template <typename Scalar>
struct QuadXAllocatorParams {
  /// Rotor hub positions r_i in {B} [m], PX4 numbering (0 FR, 1 RL, 2 FL, 3 RR); NaN until set.
  std::array<Vector3<Scalar>, 4> rotor_position_B = {
      Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN()),
      Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN()),
      Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN()),
      Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN())};
  /// Sign s_i of rotor i's reaction torque about +z_B per unit thrust: +1 clockwise seen from
  /// above, -1 counter-clockwise (default: rotors 0 and 1 CCW, 2 and 3 CW).
  std::array<Scalar, 4> rotor_yaw_sign = {Scalar(-1), Scalar(-1), Scalar(1), Scalar(1)};
  /// Yaw moment per unit thrust kappa [N m / N], > 0.
  Scalar kappa_m = Scalar(0.018);
  /// Lowest thrust of one rotor [N], >= 0.
  Scalar thrust_min_N = Scalar(0.5);
  /// Highest thrust of one rotor [N], > thrust_min_N.
  Scalar thrust_max_N = Scalar(16);

  /// nullptr when valid, otherwise what is wrong (the effectiveness matrix must also be
  /// invertible: QuadXAllocator::valid()).
  const char* validate() const {
    if (!is_finite(kappa_m) || !(kappa_m > Scalar(0))) return "allocation: kappa_m must be > 0";
    if (!is_finite(thrust_min_N) || !is_finite(thrust_max_N) || !(thrust_min_N >= Scalar(0)) ||
        !(thrust_max_N > thrust_min_N))
      return "allocation: need 0 <= thrust_min_N < thrust_max_N";
    for (std::size_t i = 0; i < 4; ++i) {
      if (!rotor_position_B[i].allFinite())
        return "allocation: rotor positions not set (use allocator_params_from_platform())";
      if (!(rotor_yaw_sign[i] == Scalar(1) || rotor_yaw_sign[i] == Scalar(-1)))
        return "allocation: rotor_yaw_sign must be +1 or -1";
    }
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }
};

/// Mixer parameters of a platform: its rotor positions, yaw signs, kappa and thrust range.
template <typename Scalar, int N>
inline QuadXAllocatorParams<Scalar> allocator_params_from_platform(
    const PlatformParams<Scalar, N>& p) {
  QuadXAllocatorParams<Scalar> a;
  a.rotor_position_B = p.rotor_position_B;
  a.rotor_yaw_sign = p.rotor_yaw_sign;
  a.kappa_m = p.rotor.kappa_m;
  a.thrust_min_N = p.rotor.thrust_min_N;
  a.thrust_max_N = p.rotor.thrust_max_N;
  return a;
}

/// Output of QuadXAllocator::allocate(): the rotor thrusts and which saturation priorities acted.
template <typename Scalar>
struct AllocationResult {
  /// Rotor thrusts [N] (PX4 numbering), each within [thrust_min_N, thrust_max_N].
  Eigen::Matrix<Scalar, 4, 1> thrust_N = Eigen::Matrix<Scalar, 4, 1>::Zero();
  Eigen::Matrix<Scalar, 4, 1> wrench_achieved = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< B t
  /// False when the wrench was not finite or the effectiveness matrix is singular; thrust_N then
  /// holds the last good thrusts.
  bool valid = true;
  bool saturated = false;  ///< any of the three below
  /// Roll and pitch torque scaled down by one common factor (their rotor spread exceeded the
  /// range).
  bool rp_reduced = false;
  /// Collective thrust moved by the smallest amount that lets roll and pitch fit.
  bool collective_shifted = false;
  /// Only a fraction in [0, 1) of the yaw torque was applied.
  bool yaw_reduced = false;
};

/// Quad-X mixer: wrench [T, tau_x, tau_y, tau_z] to four rotor thrusts through the exact inverse
/// of the effectiveness matrix B, with the saturation priorities of this header (roll/pitch, then
/// collective, then yaw). Holds the last good result; no heap, no exceptions.
template <typename Scalar>
class QuadXAllocator {
 public:
  /// A wrench [T_N, tau_x, tau_y, tau_z] (N, N m in {B}) or four rotor thrusts [N].
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  /// The effectiveness matrix B (w = B t) or its inverse.
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;

  /// Builds B from the rotor geometry and inverts it once (asserts p.valid()). A singular B (e.g.
  /// coincident rotors) is not an error here: valid() is then false and allocate() returns
  /// invalid results. Starts with all rotors at thrust_min_N.
  explicit QuadXAllocator(const QuadXAllocatorParams<Scalar>& p) : p_(p) {
    AEROMANIP_ASSERT(p.valid());
    for (int i = 0; i < 4; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      B_(0, i) = Scalar(1);
      B_(1, i) = p.rotor_position_B[k].y();
      B_(2, i) = -p.rotor_position_B[k].x();
      B_(3, i) = p.rotor_yaw_sign[k] * p.kappa_m;
    }
    // Closed-form 4x4 inverse (Eigen's cofactor specialisation: no blocked solver, no heap),
    // accepted when B B^-1 = I to 1e3 epsilon (rejects coincident rotors, kappa ~ 0).
    using std::abs;
    const Scalar det = B_.determinant();
    invertible_ = is_finite(det) && det != Scalar(0);
    if (invertible_) {
      B_inv_ = B_.inverse();
      const Scalar err = (B_ * B_inv_ - Matrix4::Identity()).cwiseAbs().maxCoeff();
      invertible_ =
          B_inv_.allFinite() && err < Scalar(1000) * std::numeric_limits<Scalar>::epsilon();
    }
    if (!invertible_) B_inv_.setZero();
    reset();
  }

  /// Params valid and the effectiveness matrix invertible.
  bool valid() const noexcept { return invertible_; }
  /// The effectiveness matrix B: rows T, tau_x, tau_y, tau_z; columns the rotors.
  const Matrix4& effectiveness() const noexcept { return B_; }
  /// B^-1 (zero when B is not invertible).
  const Matrix4& effectiveness_inverse() const noexcept { return B_inv_; }

  /// Forget the held output (all rotors at thrust_min).
  void reset() noexcept {
    last_.thrust_N.setConstant(p_.thrust_min_N);
    last_.wrench_achieved = B_ * last_.thrust_N;
    last_.valid = true;
    last_.saturated = last_.rp_reduced = last_.collective_shifted = last_.yaw_reduced = false;
  }

  /// Forward map (the mixer's inverse): w = B t.
  Vector4 wrench_from_thrusts(const Vector4& thrust_N) const noexcept { return B_ * thrust_N; }

  /// Unsaturated inverse t = B^-1 w.
  Vector4 thrusts_from_wrench(const Vector4& wrench) const noexcept { return B_inv_ * wrench; }

  /// Saturating mixer with priorities (see header). wrench = [T_N, tau_x, tau_y, tau_z].
  const AllocationResult<Scalar>& allocate(const Vector4& wrench) noexcept {
    using std::max;
    using std::min;
    if (!wrench.allFinite() || !invertible_) {
      last_.valid = false;
      return last_;
    }
    const Scalar lo = p_.thrust_min_N, hi = p_.thrust_max_N, range = hi - lo;
    AllocationResult<Scalar> r;
    // 0. The exact inverse is feasible: nothing to prioritise.
    const Vector4 t_exact = B_inv_ * wrench;
    if ((t_exact.array() >= lo).all() && (t_exact.array() <= hi).all()) {
      r.thrust_N = t_exact;
      r.wrench_achieved = B_ * t_exact;
      last_ = r;
      return last_;
    }
    const Vector4 t_T = B_inv_.col(0) * wrench(0);
    Vector4 t_rp = B_inv_.col(1) * wrench(1) + B_inv_.col(2) * wrench(2);
    const Vector4 t_y = B_inv_.col(3) * wrench(3);
    // 1. roll/pitch spread.
    const Scalar spread = t_rp.maxCoeff() - t_rp.minCoeff();
    if (spread > range) {
      t_rp *= range / spread;
      r.rp_reduced = true;
    }
    // 2. collective: the feasible shift interval of the uniform direction B^-1 e_0.
    //    For a symmetric quad B^-1 e_0 = 1/4 (1,1,1,1); in general use its components.
    Vector4 t = t_T + t_rp;
    const Vector4 u = B_inv_.col(0);  // thrust change per newton of collective
    Scalar c_lo = -std::numeric_limits<Scalar>::infinity();
    Scalar c_hi = std::numeric_limits<Scalar>::infinity();
    for (int i = 0; i < 4; ++i) {
      if (u(i) > Scalar(0)) {
        c_lo = max(c_lo, (lo - t(i)) / u(i));
        c_hi = min(c_hi, (hi - t(i)) / u(i));
      } else if (u(i) < Scalar(0)) {
        c_lo = max(c_lo, (hi - t(i)) / u(i));
        c_hi = min(c_hi, (lo - t(i)) / u(i));
      }
    }
    Scalar shift = Scalar(0);
    if (c_lo > Scalar(0))
      shift = c_lo;
    else if (c_hi < Scalar(0))
      shift = c_hi;
    if (c_lo > c_hi) shift = Scalar(0.5) * (c_lo + c_hi);  // round-off guard only
    if (shift != Scalar(0)) {
      t += shift * u;
      r.collective_shifted = true;
    }
    // 3. yaw: largest k in [0, 1] with lo <= t + k t_y <= hi.
    Scalar k = Scalar(1);
    for (int i = 0; i < 4; ++i) {
      if (t_y(i) > Scalar(0) && t(i) + t_y(i) > hi)
        k = min(k, max(Scalar(0), (hi - t(i)) / t_y(i)));
      if (t_y(i) < Scalar(0) && t(i) + t_y(i) < lo)
        k = min(k, max(Scalar(0), (lo - t(i)) / t_y(i)));
    }
    if (k < Scalar(1)) r.yaw_reduced = true;
    t += k * t_y;
    for (int i = 0; i < 4; ++i) t(i) = clamp_finite(t(i), lo, hi);  // round-off only
    r.thrust_N = t;
    r.wrench_achieved = B_ * t;
    r.saturated = r.rp_reduced || r.collective_shifted || r.yaw_reduced;
    r.valid = true;
    last_ = r;
    return last_;
  }

  /// The parameters given at construction.
  const QuadXAllocatorParams<Scalar>& params() const noexcept { return p_; }

 private:
  QuadXAllocatorParams<Scalar> p_;
  Matrix4 B_ = Matrix4::Zero();
  Matrix4 B_inv_ = Matrix4::Zero();
  bool invertible_ = false;
  AllocationResult<Scalar> last_;
};

}  // namespace aeromanip
