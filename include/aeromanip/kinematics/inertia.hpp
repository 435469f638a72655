#pragma once
// Rigid-body inertia tensors: the parallel-axis theorem and a change of axes.
//
// Conventions (docs/conventions.md): an inertia tensor I is a symmetric 3x3 matrix in kg m^2
// with I w the angular momentum of the body spinning at w about the reference point. R_AB maps
// {B} coordinates to {A} coordinates (v_A = R_AB * v_B).
//
// Parallel-axis (Huygens-Steiner) theorem: a body of mass m whose centre of mass lies at d from a
// point o has, about o, the inertia I_o = I_c + m (|d|^2 1 - d d^T) = I_c + m [d]x^T [d]x, with
// I_c the inertia about the centre of mass (any axes, as long as d and I_c use the same ones).
// Changing axes: I_A = R_AB I_B R_AB^T.

#include <Eigen/Core>

#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

/// The term the parallel-axis theorem adds to the inertia about the centre of mass when the
/// reference point moves by d from it: m (|d|^2 1 - d d^T) [kg m^2]. Symmetric, positive
/// semi-definite, zero along d.
template <typename Derived>
inline Matrix3<typename Derived::Scalar> parallel_axis_term(typename Derived::Scalar mass_kg,
                                                            const Eigen::MatrixBase<Derived>& d_m) {
  using Scalar = typename Derived::Scalar;
  const Vector3<Scalar> d = d_m;
  return Matrix3<Scalar>(mass_kg *
                         (d.squaredNorm() * Matrix3<Scalar>::Identity() - d * d.transpose()));
}

/// Inertia about a point o, from the inertia about the centre of mass and the centre of mass
/// d_m seen from o: I_c + parallel_axis_term(m, d).
template <typename Scalar, typename Derived>
inline Matrix3<Scalar> inertia_about_point(const Matrix3<Scalar>& inertia_com_kgm2, Scalar mass_kg,
                                           const Eigen::MatrixBase<Derived>& d_m) {
  return Matrix3<Scalar>(inertia_com_kgm2 + parallel_axis_term(mass_kg, d_m));
}

/// The same inertia expressed in {A} axes: R_AB I_B R_AB^T.
template <typename Scalar>
inline Matrix3<Scalar> rotate_inertia(const Matrix3<Scalar>& R_AB,
                                      const Matrix3<Scalar>& inertia_B_kgm2) {
  return Matrix3<Scalar>(R_AB * inertia_B_kgm2 * R_AB.transpose());
}

}  // namespace aeromanip
