#pragma once
// Collective thrust and body torque expressed the way PX4's control allocator expects its
// `vehicle_thrust_setpoint` / `vehicle_torque_setpoint` inputs, for flight stacks whose PX4 does
// the mixing (as on the paper's hardware, where a customised PX4 turns thrust and torque into
// rotor commands).
//
// Frames: PX4's body frame is FRD, ours FLU: v_FRD = diag(1, -1, -1) v_FLU
// (docs/conventions.md). A positive collective pushes along -z_FRD.
//
// Normalisation (PX4's ControlAllocationPseudoInverse, with the actuator effectiveness of
// ActuatorEffectivenessRotors, CA_ROTORi_CT = the rotor's maximum thrust so that a normalised
// actuator u_i in [0, 1] gives thrust u_i * thrust_max):
//   B = effectiveness per normalised actuator, rows [tau_x, tau_y, tau_z, F_z] in FRD, M = B^-1;
//   roll/pitch scale s_rp = max over the two columns of sqrt(|M_col|^2 / (n_nonzero / 2)),
//   yaw scale s_y = max_i M_i,yaw, thrust scale s_T = sum_i |M_i,Fz| / n_nonzero;
//   the normalised setpoint of an axis is the physical value times its scale, so that PX4's
//   mixer (M with its columns divided by the scales) reproduces the same actuator commands.
// For the symmetric quad-X this gives thrust_sp_z = -T / (4 thrust_max) and
// torque_sp = s o tau_FRD. The map is linear and computed once at construction; no heap.

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "aeromanip/control/allocation.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

/// Normalised PX4 setpoints of one wrench, in FRD (see the header comment).
template <typename Scalar>
struct Px4Setpoints {
  Vector3<Scalar> thrust_FRD = Vector3<Scalar>::Zero();  ///< vehicle_thrust_setpoint.xyz
  Vector3<Scalar> torque_FRD = Vector3<Scalar>::Zero();  ///< vehicle_torque_setpoint.xyz
};

/// The linear map from a wrench [T, tau] in FLU to PX4's normalised thrust and torque setpoints,
/// with the per-axis scales of PX4's pseudo-inverse allocation (header comment).
template <typename Scalar>
class Px4SetpointScaling {
 public:
  /// A wrench [T_N, tau_x, tau_y, tau_z] (FLU) or the four scales.
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  /// An effectiveness matrix.
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;

  /// Invalid map (zero scales): every setpoint is zero.
  Px4SetpointScaling() = default;

  /// From the allocator's effectiveness (FLU, per newton of rotor thrust: rows [T, tau_x,
  /// tau_y, tau_z]) and the rotors' maximum thrust.
  Px4SetpointScaling(const Matrix4& B_FLU_per_N, Scalar thrust_max_N) noexcept {
    using std::abs;
    using std::max;
    using std::sqrt;
    Matrix4 B;  // rows tau_x, tau_y, tau_z, F_z (FRD), per normalised actuator
    B.row(0) = thrust_max_N * B_FLU_per_N.row(1);
    B.row(1) = -thrust_max_N * B_FLU_per_N.row(2);
    B.row(2) = -thrust_max_N * B_FLU_per_N.row(3);
    B.row(3) = -thrust_max_N * B_FLU_per_N.row(0);
    const Scalar det = B.determinant();
    if (!is_finite(det) || det == Scalar(0)) return;
    const Matrix4 M = B.inverse();
    const Scalar nz = Scalar(1e-3) * M.cwiseAbs().maxCoeff();
    const auto count = [&](int c) {
      int n = 0;
      for (int i = 0; i < 4; ++i)
        if (abs(M(i, c)) > nz) ++n;
      return n;
    };
    const auto rp = [&](int c) {
      const int n = count(c);
      return n > 0 ? sqrt(M.col(c).squaredNorm() / (Scalar(n) / Scalar(2))) : Scalar(1);
    };
    const Scalar s_rp = max(rp(0), rp(1));
    const Scalar s_y = M.col(2).maxCoeff();
    const int nT = count(3);
    const Scalar s_T = nT > 0 ? M.col(3).cwiseAbs().sum() / Scalar(nT) : Scalar(1);
    scale_ << s_rp, s_rp, s_y, s_T;
    valid_ = scale_.allFinite() && (scale_.array() > Scalar(0)).all();
    if (!valid_) scale_.setZero();
  }

  /// False when the effectiveness was singular or gave a non-positive scale (the scales are then
  /// zero).
  bool valid() const noexcept { return valid_; }
  /// [s_roll, s_pitch, s_yaw, s_thrust] (normalised units per N m, resp. per N).
  const Vector4& scale() const noexcept { return scale_; }

  /// Setpoints from a wrench [T_N, tau_x, tau_y, tau_z] in FLU.
  Px4Setpoints<Scalar> from_wrench(const Vector4& wrench_FLU) const noexcept {
    Px4Setpoints<Scalar> s;
    s.thrust_FRD.z() = -scale_(3) * wrench_FLU(0);
    s.torque_FRD << scale_(0) * wrench_FLU(1), -scale_(1) * wrench_FLU(2),
        -scale_(2) * wrench_FLU(3);
    return s;
  }

 private:
  Vector4 scale_ = Vector4::Zero();
  bool valid_ = false;
};

}  // namespace aeromanip
