#pragma once
// Rigid multibody dynamics of the floating base + N-joint serial arm (+ a rigidly grasped
// payload): joint-space mass matrix by the composite-rigid-body algorithm (CRBA), bias forces and
// inverse dynamics by the recursive Newton-Euler algorithm (RNEA), forward dynamics by a Cholesky
// solve of M(q) qacc = tau - h(q, v). Fixed-size types only, no allocation, no exceptions.
//
// Generalised coordinates (MuJoCo's free joint + hinges, so the two engines can be compared
// entry by entry, docs/simulation.md):
//   configuration  (p_WB, q_WB, q)          q_WB unit quaternion, {B} -> {W}; q joint angles
//   velocity  v = (v_WB, omega_B, q_dot)    v_WB: base origin velocity in {W};
//                                           omega_B: base angular velocity in {B};  nv = 6 + N
//   qacc = (d/dt v_WB, d/dt omega_B, q_ddot)
// The equations of motion (the paper's eq. (dyn_true) in these coordinates) are
//   M(q) qacc + h(q, v) = tau,   h = C(q, v) v + g(q)   (MuJoCo's qfrc_bias)
// with tau = (f_W, n_B, tau_joint): a force in {W} and a moment in {B} acting on the base at its
// origin, and joint torques.
//
// Algorithm: every spatial quantity is expressed in the frame coincident with {B} at the current
// instant, as a 6-vector (angular; linear) about the {B} origin (Featherstone's notation). A body
// of mass m, centre of mass c and inertia I_c about it has spatial inertia
//   [[J, [m c]x], [-[m c]x, m 1]],  J = I_c + m [c]x^T [c]x  (inertia about the origin),
// which is stored as (m, h = m c, J). The base's spatial velocity is (omega_B, R_WB^T v_WB); a
// revolute joint about unit axis a through point p has motion subspace S = (a, p x a). CRBA then
// needs no frame transforms at all: M_jk = S_j . (Ic_k S_k) with Ic_k the composite inertia of
// links k..N, M_base = Ic_0. RNEA propagates V_i = V_{i-1} + S_i qd_i, A_i = A_{i-1} + S_i qdd_i +
// (V_i x S_i) qd_i, with the base acceleration A_0 = (omega_B_dot, R^T a_WB - omega_B x v_B - R^T
// g) (gravity as a fictitious upward acceleration), f_i = I_i A_i + V_i x* I_i V_i, and sums the
// forces back to the root. The base block is finally rotated into the mixed (world linear, body
// angular) coordinates above.
//
// Calling convention (Pinocchio's): MultibodyModel is the constant description, MultibodyData the
// preallocated workspace. The algorithms are free functions taking (model, data, inputs); each
// writes the Data fields it names and returns a const reference to its result (valid until the
// next call that writes the same field). compute_kinematics() comes first for a configuration
// and returns false (Data untouched) on non-finite input; crba(), rnea() and bias_forces() then
// read its fields. Functions named after what they return (com_B, total_mass, kinetic_energy,
// gravity_potential) only read Data and take it const.
//
// Position kinematics: compute_kinematics() walks the chain itself instead of calling
// kinematics/forward_kinematics.hpp, because the dynamics need the link frames in {B} (not {W}),
// the motion subspaces S and the spatial inertias from the same pass, and the pass runs once per
// dynamics evaluation (four times per RK4 step): it rotates with the sine and cosine of each joint
// angle directly (Rodrigues' formula for a unit axis, detail::axis_rotation) rather than through
// so3_exp's rotation-vector form with its small-angle branch, and builds no SE3 products.
// tests/sim/test_multibody.cpp checks both against each other (frames, axes, rotations).
//
// Payload: grasp() in the plant adds a LinkInertia given in {E} to the last link (combined mass,
// centre of mass and parallel-axis inertia), so M and h change abruptly with the velocity kept,
// exactly like changing body_mass/body_inertia of a welded child body in MuJoCo.

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/kinematics/inertia.hpp"

namespace aeromanip {
namespace sim {

/// Combine two rigid inertias given in the same frame (masses add, CoM averages, parallel axis).
template <typename Scalar>
inline LinkInertia<Scalar> combine_inertia(const LinkInertia<Scalar>& a,
                                           const LinkInertia<Scalar>& b) {
  LinkInertia<Scalar> out;
  out.mass_kg = a.mass_kg + b.mass_kg;
  if (!(out.mass_kg > Scalar(0))) return a;
  out.com_m = (a.mass_kg * a.com_m + b.mass_kg * b.com_m) / out.mass_kg;
  out.inertia_com_kgm2 = a.inertia_com_kgm2 + parallel_axis_term(a.mass_kg, a.com_m - out.com_m) +
                         b.inertia_com_kgm2 + parallel_axis_term(b.mass_kg, b.com_m - out.com_m);
  return out;
}

/// Express an inertia given in frame {A} in frame {C}, where T_CA is {A} in {C}.
template <typename Scalar>
inline LinkInertia<Scalar> transform_inertia(const SE3<Scalar>& T_CA,
                                             const LinkInertia<Scalar>& I) {
  LinkInertia<Scalar> out;
  out.mass_kg = I.mass_kg;
  out.com_m = T_CA * I.com_m;
  out.inertia_com_kgm2 = rotate_inertia(T_CA.rotation(), I.inertia_com_kgm2);
  return out;
}

/// nullptr when every link has a length: each joint after the first lies away from its parent
/// joint and {E} away from the last joint; otherwise "zero link length" or "zero last-link
/// length". Coincident frames make a link without extent (and the MJCF writer's capsules
/// degenerate).
template <typename Scalar, int N>
inline const char* link_length_problem(const ArmModel<Scalar, N>& arm) {
  for (std::size_t i = 1; i < static_cast<std::size_t>(N); ++i)
    if (!(arm.joints[i].T_parent_joint.translation().norm() > Scalar(0))) return "zero link length";
  if (!(arm.T_last_E.translation().norm() > Scalar(0))) return "zero last-link length";
  return nullptr;
}

/// Constant description of the multibody system (Pinocchio's Model). Fill it and call
/// finalize() (Plant builds it from its PlatformParams); validate() explains what is wrong.
template <typename Scalar, int N>
struct MultibodyModel {
  static constexpr int kJoints = N;  ///< number of arm joints
  static constexpr int kNv = 6 + N;  ///< velocity dimension nv
  LinkInertia<Scalar> base;          ///< base inertia in {B}
  ArmModel<Scalar, N> arm;           ///< kinematics and link inertias (already scaled)
  bool payload_attached = false;     ///< payload welded to the last link
  LinkInertia<Scalar> payload;       ///< payload inertia in {E} (used when attached)
  Vector3<Scalar> gravity_W = Vector3<Scalar>(
      Scalar(0), Scalar(0), -kGravity<Scalar>);  ///< gravitational acceleration in {W} [m/s^2]
  /// Effective link inertias in each link frame: arm links, the last one plus the payload.
  std::array<LinkInertia<Scalar>, static_cast<std::size_t>(N)> link_inertia;

  /// Recompute link_inertia from arm and payload (call after changing either).
  void finalize() {
    for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i)
      link_inertia[i] = arm.joints[i].link;
    if (payload_attached && payload.mass_kg > Scalar(0)) {
      auto& last = link_inertia[static_cast<std::size_t>(N - 1)];
      last = combine_inertia(last, transform_inertia(arm.T_last_E, payload));
    }
  }

  /// Total mass [kg]: base and links (with the payload when attached); needs finalize().
  Scalar total_mass_kg() const {
    Scalar m = base.mass_kg;
    for (const auto& l : link_inertia) m += l.mass_kg;
    return m;
  }

  /// nullptr when physically valid, otherwise a static message naming the problem.
  const char* validate() const {
    if (!base.valid()) return "base inertia invalid (mass <= 0 or inertia not SPD/realisable)";
    if (!arm.valid()) return "arm model invalid (link inertia, axis, limits or transforms)";
    if (const char* why = link_length_problem(arm)) return why;
    if (payload_attached && !payload.valid()) return "payload inertia invalid";
    if (!gravity_W.allFinite()) return "gravity not finite";
    return nullptr;
  }
};

/// Preallocated workspace (Pinocchio's Data). nv = 6 + N; bodies are numbered 0 = base,
/// i + 1 = link i (N + 1 bodies); "[n] a x b" is an array of n matrices of a rows and b columns.
/// Written by: (K) compute_kinematics, (C) crba, (R) rnea, (H) bias_forces, (S) the caller of
/// cholesky_solve.
template <typename Scalar, int N>
struct MultibodyData {
  static constexpr int kNv = 6 + N;                  ///< velocity dimension nv
  using MatrixNv = Eigen::Matrix<Scalar, kNv, kNv>;  ///< nv x nv
  using VectorNv = Eigen::Matrix<Scalar, kNv, 1>;    ///< nv x 1
  static constexpr std::size_t kBodies =
      static_cast<std::size_t>(N + 1);  ///< N + 1 bodies: the base and the links

  /// 3 x 3, base attitude {B} -> {W} (K).
  Matrix3<Scalar> R_WB = Matrix3<Scalar>::Identity();
  /// [N] 3 x 3, link frame {L_i} -> {B} (K).
  std::array<Matrix3<Scalar>, static_cast<std::size_t>(N)> R_BL;
  /// [N] 3 x 1 [m], joint i origin in {B} (K).
  std::array<Vector3<Scalar>, static_cast<std::size_t>(N)> p_BL;
  /// [N] 3 x 1, unit joint axis a_i in {B}: angular part of the motion subspace (K).
  std::array<Vector3<Scalar>, static_cast<std::size_t>(N)> S_ang;
  /// [N] 3 x 1 [m], p_BL_i x a_i: linear part of the motion subspace at the {B} origin (K).
  std::array<Vector3<Scalar>, static_cast<std::size_t>(N)> S_lin;
  /// [N + 1] [kg], body masses (K).
  std::array<Scalar, kBodies> m;
  /// [N + 1] 3 x 1 [kg m], first moments m c about the {B} origin, {B} axes (K).
  std::array<Vector3<Scalar>, kBodies> h;
  /// [N + 1] 3 x 3 [kg m^2], inertias about the {B} origin, {B} axes (K).
  std::array<Matrix3<Scalar>, kBodies> J;
  /// nv x nv, joint-space mass matrix M(q), symmetric (C).
  MatrixNv M = MatrixNv::Zero();
  /// nv x 1, bias forces h(q, v) = C(q, v) v + g(q) (H).
  VectorNv bias = VectorNv::Zero();
  /// nv x 1, generalised forces of the last inverse-dynamics call (R).
  VectorNv tau = VectorNv::Zero();
  /// nv x nv, Cholesky factor of the last solve, lower triangle (S).
  MatrixNv L = MatrixNv::Zero();
};

/// Solve A x = b for symmetric positive definite A (n x n) by a fixed-size Cholesky
/// factorisation with compile-time loop bounds (Eigen::LLT's kernels are written for dynamic
/// sizes; docs/simulation.md gives the plant's speed). Only the lower triangle of A is read. L
/// receives the factor. Returns false (x untouched) when A is not numerically positive definite.
template <typename Scalar, int n>
inline bool cholesky_solve(const Eigen::Matrix<Scalar, n, n>& A, Eigen::Matrix<Scalar, n, n>& L,
                           const Eigen::Matrix<Scalar, n, 1>& b, Eigen::Matrix<Scalar, n, 1>& x) {
  using std::sqrt;
  std::array<Scalar, static_cast<std::size_t>(n)> inv_diag;
  for (int j = 0; j < n; ++j) {
    Scalar d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > Scalar(0))) return false;
    const Scalar ljj = sqrt(d);
    L(j, j) = ljj;
    const Scalar inv = Scalar(1) / ljj;
    inv_diag[static_cast<std::size_t>(j)] = inv;
    for (int i = j + 1; i < n; ++i) {
      Scalar v = A(i, j);
      for (int k = 0; k < j; ++k) v -= L(i, k) * L(j, k);
      L(i, j) = v * inv;
    }
  }
  std::array<Scalar, static_cast<std::size_t>(n)> y;
  for (int i = 0; i < n; ++i) {
    Scalar v = b(i);
    for (int k = 0; k < i; ++k) v -= L(i, k) * y[static_cast<std::size_t>(k)];
    y[static_cast<std::size_t>(i)] = v * inv_diag[static_cast<std::size_t>(i)];
  }
  for (int i = n - 1; i >= 0; --i) {
    Scalar v = y[static_cast<std::size_t>(i)];
    for (int k = i + 1; k < n; ++k) v -= L(k, i) * x(k);
    x(i) = v * inv_diag[static_cast<std::size_t>(i)];
  }
  return true;
}

namespace detail {
// Rotation by angle about a unit axis from precomputed sin/cos (Rodrigues).
// R = c 1 + s [a]x + (1 - c) a a^T for a unit axis a.
template <typename Scalar>
inline Matrix3<Scalar> axis_rotation(const Vector3<Scalar>& a, Scalar s, Scalar c) {
  const Scalar t = Scalar(1) - c;
  Matrix3<Scalar> R;
  R << c + t * a.x() * a.x(), t * a.x() * a.y() - s * a.z(), t * a.x() * a.z() + s * a.y(),
      t * a.x() * a.y() + s * a.z(), c + t * a.y() * a.y(), t * a.y() * a.z() - s * a.x(),
      t * a.x() * a.z() - s * a.y(), t * a.y() * a.z() + s * a.x(), c + t * a.z() * a.z();
  return R;
}
}  // namespace detail

/// Position-level kinematics and spatial inertias for configuration (q_WB, q): writes R_WB, R_BL,
/// p_BL, S_ang, S_lin, m, h, J. p_WB does not enter the dynamics (translation invariance).
/// Returns false, with data untouched, on non-finite input.
template <typename Scalar, int N, typename DerivedQ>
inline bool compute_kinematics(const MultibodyModel<Scalar, N>& model,
                               MultibodyData<Scalar, N>& data, const Quaternion<Scalar>& q_WB,
                               const Eigen::MatrixBase<DerivedQ>& q) {
  using std::cos;
  using std::sin;
  if (!q.allFinite() || !q_WB.coeffs().allFinite()) return false;
  data.R_WB = q_WB.normalized().toRotationMatrix();
  Matrix3<Scalar> R = model.arm.T_B_mount.rotation();
  Vector3<Scalar> p = model.arm.T_B_mount.translation();
  const auto put_inertia = [&data](std::size_t b, const LinkInertia<Scalar>& L,
                                   const Matrix3<Scalar>& R_BL, const Vector3<Scalar>& p_BL) {
    const Vector3<Scalar> c = p_BL + R_BL * L.com_m;
    const Scalar m = L.mass_kg;
    data.m[b] = m;
    data.h[b] = m * c;
    data.J[b] = rotate_inertia(R_BL, L.inertia_com_kgm2) + parallel_axis_term(m, c);
  };
  {  // base: already in {B}
    const Vector3<Scalar>& c = model.base.com_m;
    const Scalar m = model.base.mass_kg;
    data.m[0] = m;
    data.h[0] = m * c;
    data.J[0] = inertia_about_point(model.base.inertia_com_kgm2, m, c);
  }
  for (int i = 0; i < N; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const auto& jnt = model.arm.joints[k];
    p += R * jnt.T_parent_joint.translation();
    R = R * jnt.T_parent_joint.rotation();
    const Vector3<Scalar> a = R * jnt.axis;
    R = R * detail::axis_rotation(jnt.axis, sin(q(i)), cos(q(i)));
    data.R_BL[k] = R;
    data.p_BL[k] = p;
    data.S_ang[k] = a;
    data.S_lin[k] = p.cross(a);
    put_inertia(k + 1, model.link_inertia[k], R, p);
  }
  return true;
}

/// Joint-space mass matrix by CRBA (needs compute_kinematics first): writes data.M (symmetric)
/// and returns it.
template <typename Scalar, int N>
inline const typename MultibodyData<Scalar, N>::MatrixNv& crba(MultibodyData<Scalar, N>& data) {
  // Composite inertias, accumulated from the tip; F_k = Ic_k S_k as they become available.
  Scalar mc(0);
  Vector3<Scalar> hc = Vector3<Scalar>::Zero();
  Matrix3<Scalar> Jc = Matrix3<Scalar>::Zero();
  std::array<Vector3<Scalar>, static_cast<std::size_t>(N)> F_ang, F_lin;
  for (int i = N - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    mc += data.m[k + 1];
    hc += data.h[k + 1];
    Jc += data.J[k + 1];
    const Vector3<Scalar>& a = data.S_ang[k];
    const Vector3<Scalar>& s = data.S_lin[k];
    F_ang[k] = Jc * a + hc.cross(s);
    F_lin[k] = mc * s - hc.cross(a);
  }
  mc += data.m[0];
  hc += data.h[0];
  Jc += data.J[0];
  auto& M = data.M;
  const Matrix3<Scalar>& R = data.R_WB;
  M.template block<3, 3>(0, 0) = mc * Matrix3<Scalar>::Identity();
  // Rows v_W, columns omega_B: R * (-[hc]x).
  M.template block<3, 3>(0, 3) = -(R * hat(hc));
  M.template block<3, 3>(3, 0) = M.template block<3, 3>(0, 3).transpose();
  M.template block<3, 3>(3, 3) = Jc;
  for (int i = 0; i < N; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vector3<Scalar> fW = R * F_lin[k];
    M.template block<3, 1>(0, 6 + i) = fW;
    M.template block<1, 3>(6 + i, 0) = fW.transpose();
    M.template block<3, 1>(3, 6 + i) = F_ang[k];
    M.template block<1, 3>(6 + i, 3) = F_ang[k].transpose();
    for (int j = 0; j <= i; ++j) {
      const std::size_t l = static_cast<std::size_t>(j);
      const Scalar v = data.S_ang[l].dot(F_ang[k]) + data.S_lin[l].dot(F_lin[k]);
      M(6 + j, 6 + i) = v;
      M(6 + i, 6 + j) = v;
    }
  }
  return M;
}

namespace detail {
// RNEA into tau (see rnea()); reads only the kinematics fields of data.
template <typename Scalar, int N, typename DerivedV, typename DerivedA>
inline void rnea_into(const MultibodyModel<Scalar, N>& model, const MultibodyData<Scalar, N>& data,
                      const Eigen::MatrixBase<DerivedV>& v, const Eigen::MatrixBase<DerivedA>& qacc,
                      bool with_gravity, Eigen::Matrix<Scalar, 6 + N, 1>& tau) {
  using V3 = Vector3<Scalar>;
  const Matrix3<Scalar>& R = data.R_WB;
  const Matrix3<Scalar> Rt = R.transpose();
  // Base spatial velocity/acceleration in {B} coordinates.
  V3 w = v.template segment<3>(3);
  V3 vl = Rt * V3(v.template segment<3>(0));
  V3 dw = qacc.template segment<3>(3);
  V3 dvl = Rt * V3(qacc.template segment<3>(0)) - w.cross(vl);
  if (with_gravity) dvl -= Rt * model.gravity_W;
  const auto body_force = [&data](std::size_t b, const V3& w_, const V3& v_, const V3& dw_,
                                  const V3& dv_, V3& n, V3& f) {
    const Scalar m = data.m[b];
    const V3& hh = data.h[b];
    const Matrix3<Scalar>& J = data.J[b];
    // I A
    n = J * dw_ + hh.cross(dv_);
    f = m * dv_ - hh.cross(dw_);
    // V x* (I V)
    const V3 L = J * w_ + hh.cross(v_);
    const V3 P = m * v_ - hh.cross(w_);
    n += w_.cross(L) + v_.cross(P);
    f += w_.cross(P);
  };
  std::array<V3, static_cast<std::size_t>(N + 1)> fn, ff;
  body_force(0, w, vl, dw, dvl, fn[0], ff[0]);
  for (int i = 0; i < N; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const V3& a = data.S_ang[k];
    const V3& s = data.S_lin[k];
    const Scalar qd = v(6 + i);
    const Scalar qdd = qacc(6 + i);
    // A_i = A_{i-1} + S qdd + (V_{i-1} x S) qd, then V_i = V_{i-1} + S qd.
    dw += a * qdd + w.cross(a) * qd;
    dvl += s * qdd + (w.cross(s) + vl.cross(a)) * qd;
    w += a * qd;
    vl += s * qd;
    body_force(k + 1, w, vl, dw, dvl, fn[k + 1], ff[k + 1]);
  }
  V3 Fn = V3::Zero(), Ff = V3::Zero();
  for (int i = N - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    Fn += fn[k + 1];
    Ff += ff[k + 1];
    tau(6 + i) = data.S_ang[k].dot(Fn) + data.S_lin[k].dot(Ff);
  }
  Fn += fn[0];
  Ff += ff[0];
  tau.template segment<3>(0) = R * Ff;
  tau.template segment<3>(3) = Fn;
}
}  // namespace detail

/// Inverse dynamics by RNEA (needs compute_kinematics first): writes data.tau = M(q) qacc +
/// h(q, v) and returns it. v and qacc have nv rows. With qacc = 0 this is the bias h (MuJoCo's
/// qfrc_bias); gravity is included when with_gravity is true.
template <typename Scalar, int N, typename DerivedV, typename DerivedA>
inline const typename MultibodyData<Scalar, N>::VectorNv& rnea(
    const MultibodyModel<Scalar, N>& model, MultibodyData<Scalar, N>& data,
    const Eigen::MatrixBase<DerivedV>& v, const Eigen::MatrixBase<DerivedA>& qacc,
    bool with_gravity = true) {
  detail::rnea_into(model, data, v, qacc, with_gravity, data.tau);
  return data.tau;
}

/// Bias forces h(q, v) = C(q, v) v + g(q), RNEA with qacc = 0 (needs compute_kinematics first):
/// writes data.bias and returns it. data.tau is left alone.
template <typename Scalar, int N, typename DerivedV>
inline const typename MultibodyData<Scalar, N>::VectorNv& bias_forces(
    const MultibodyModel<Scalar, N>& model, MultibodyData<Scalar, N>& data,
    const Eigen::MatrixBase<DerivedV>& v) {
  detail::rnea_into(model, data, v, Eigen::Matrix<Scalar, 6 + N, 1>::Zero(), true, data.bias);
  return data.bias;
}

/// Centre of mass of the whole system in {B} (needs compute_kinematics first).
template <typename Scalar, int N>
inline Vector3<Scalar> com_B(const MultibodyData<Scalar, N>& data) {
  Scalar m(0);
  Vector3<Scalar> h = Vector3<Scalar>::Zero();
  for (std::size_t b = 0; b < static_cast<std::size_t>(N + 1); ++b) {
    m += data.m[b];
    h += data.h[b];
  }
  return h / m;
}

/// Total mass [kg] (needs compute_kinematics first).
template <typename Scalar, int N>
inline Scalar total_mass(const MultibodyData<Scalar, N>& data) {
  Scalar m(0);
  for (std::size_t b = 0; b < static_cast<std::size_t>(N + 1); ++b) m += data.m[b];
  return m;
}

/// Kinetic energy 0.5 v^T M v (needs crba first).
template <typename Scalar, int N, typename DerivedV>
inline Scalar kinetic_energy(const MultibodyData<Scalar, N>& data,
                             const Eigen::MatrixBase<DerivedV>& v) {
  return Scalar(0.5) * v.dot(data.M * v);
}

/// Gravitational potential energy -m g . c_W relative to the world origin.
template <typename Scalar, int N>
inline Scalar gravity_potential(const MultibodyModel<Scalar, N>& model,
                                const MultibodyData<Scalar, N>& data, const Vector3<Scalar>& p_WB) {
  const Vector3<Scalar> c_W = p_WB + data.R_WB * com_B(data);
  return -total_mass(data) * model.gravity_W.dot(c_W);
}

}  // namespace sim
}  // namespace aeromanip
