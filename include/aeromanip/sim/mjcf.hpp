#pragma once
// MJCF writer: the same multibody model as sim/multibody.hpp, written for MuJoCo (2.2.2) from the
// same parameters, so the two engines can be compared (tests/sim, examples/bench_plant).
// Init-time code: returns std::string (allocates); never call it on a control path.
//
// Mapping (docs/simulation.md):
//  - body "base" with a free joint; its frame is {B} (origin at the base CoM), explicit
//    <inertial> (MuJoCo diagonalises fullinertia itself);
//  - body "link<i>" at T_B_mount * T_parent_joint_1 (i = 1) or T_parent_joint_i (i > 1) in its
//    parent, so MuJoCo's body frame at q = 0 is our {L_i}; a hinge with our axis at the body
//    origin, stiffness and damping from the (randomised) joint actuator parameters, springref 0,
//    no range limit (the soft end stop is an applied torque, sim/actuators.hpp);
//  - body "payload" welded to the last link at T_last_E (our {E}); it carries the payload
//    inertia when one is grasped (MuJoCo: body_mass/body_inertia changed at run time);
//  - sites "rotor<i>" at rotor_position_B (rotor forces are applied by the adapter through
//    xfrc_applied, so MuJoCo and our plant share the motor and actuator models);
//  - option: the timestep, integrator (Euler or RK4), gravity (0, 0, -kGravity), contacts
//    disabled (the plant has none), small njmax/nconmax (fast mj_resetData).
// Geoms are visual only (contype = conaffinity = 0, mass taken from <inertial>).

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cstdio>
#include <string>

#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/sim/multibody.hpp"

namespace aeromanip {
namespace sim {

/// Options of write_mjcf().
struct MjcfOptions {
  double timestep_s = 1.0 / 300.0;  ///< MuJoCo physics timestep
  bool rk4 = false;                 ///< false: Euler (semi-implicit, implicit damping), true: RK4
};

namespace detail {
inline std::string fmt(double x) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}
template <typename Derived>
inline std::string fmt_vec(const Eigen::MatrixBase<Derived>& v) {
  std::string s;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i) s += ' ';
    s += fmt(static_cast<double>(v(i)));
  }
  return s;
}
template <typename Scalar>
inline std::string fmt_quat(const Matrix3<Scalar>& R) {
  const Eigen::Quaterniond q(R.template cast<double>());
  return fmt(q.w()) + " " + fmt(q.x()) + " " + fmt(q.y()) + " " + fmt(q.z());
}
template <typename Scalar>
inline std::string inertial(const LinkInertia<Scalar>& L) {
  const Matrix3<double> I = L.inertia_com_kgm2.template cast<double>();
  return "<inertial pos=\"" + fmt_vec(L.com_m.template cast<double>()) + "\" mass=\"" +
         fmt(static_cast<double>(L.mass_kg)) + "\" fullinertia=\"" + fmt(I(0, 0)) + " " +
         fmt(I(1, 1)) + " " + fmt(I(2, 2)) + " " + fmt(I(0, 1)) + " " + fmt(I(0, 2)) + " " +
         fmt(I(1, 2)) + "\"/>";
}
}  // namespace detail

/// MJCF of the multibody model (as the plant holds it, randomised or not) with the joints'
/// stiffness/damping given per joint.
template <typename Scalar, int N>
inline std::string write_mjcf(const PlatformParams<Scalar, N>& platform,
                              const MultibodyModel<Scalar, N>& model,
                              const MjcfOptions& opt = MjcfOptions()) {
  using detail::fmt;
  using detail::fmt_vec;
  std::string x;
  x += "<mujoco model=\"aeromanip\">\n";
  x += "  <compiler angle=\"radian\"/>\n";
  x += "  <option timestep=\"" + fmt(opt.timestep_s) + "\" integrator=\"" +
       std::string(opt.rk4 ? "RK4" : "Euler") + "\" gravity=\"" +
       fmt_vec(model.gravity_W.template cast<double>()) + "\">\n";
  x += "    <flag contact=\"disable\"/>\n  </option>\n";
  x += "  <size njmax=\"20\" nconmax=\"5\"/>\n";
  x += "  <worldbody>\n";
  x += "    <body name=\"base\" pos=\"0 0 0\">\n";
  x += "      <freejoint name=\"root\"/>\n";
  x += "      " + detail::inertial(model.base) + "\n";
  const double L = static_cast<double>(platform.base.arm_length_m);
  x += "      <geom type=\"box\" size=\"" + fmt(0.5 * L) + " " + fmt(0.5 * L) +
       " 0.03\" contype=\"0\" conaffinity=\"0\"/>\n";
  for (std::size_t i = 0; i < 4; ++i)
    x += "      <site name=\"rotor" + std::to_string(i) + "\" pos=\"" +
         fmt_vec(platform.rotor_position_B[i].template cast<double>()) + "\" size=\"" +
         fmt(0.5 * static_cast<double>(platform.rotor.prop_diameter_m)) + "\"/>\n";
  std::string indent = "      ";
  for (int i = 0; i < N; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const auto& j = model.arm.joints[k];
    const SE3<Scalar> T = i == 0 ? model.arm.T_B_mount * j.T_parent_joint : j.T_parent_joint;
    x += indent + "<body name=\"link" + std::to_string(i + 1) + "\" pos=\"" +
         fmt_vec(T.translation().template cast<double>()) + "\" quat=\"" +
         detail::fmt_quat(T.rotation()) + "\">\n";
    indent += "  ";
    x += indent + "<joint name=\"joint" + std::to_string(i + 1) + "\" type=\"hinge\" axis=\"" +
         fmt_vec(j.axis.template cast<double>()) + "\" stiffness=\"" +
         fmt(static_cast<double>(platform.joint_actuators[k].stiffness_Nm_per_rad)) +
         "\" damping=\"" +
         fmt(static_cast<double>(platform.joint_actuators[k].damping_Nms_per_rad)) +
         "\" springref=\"0\"/>\n";
    x += indent + detail::inertial(j.link) + "\n";
    const Vector3<double> tip = (i + 1 < N ? model.arm.joints[k + 1].T_parent_joint.translation()
                                           : model.arm.T_last_E.translation())
                                    .template cast<double>();
    x += indent + "<geom type=\"capsule\" fromto=\"0 0 0 " + fmt_vec(tip) +
         "\" size=\"0.01\" contype=\"0\" conaffinity=\"0\"/>\n";
  }
  x += indent + "<body name=\"payload\" pos=\"" +
       fmt_vec(model.arm.T_last_E.translation().template cast<double>()) + "\" quat=\"" +
       detail::fmt_quat(model.arm.T_last_E.rotation()) + "\">\n";
  if (model.payload_attached && model.payload.mass_kg > Scalar(0))
    x += indent + "  " + detail::inertial(model.payload) + "\n";
  x += indent + "  <site name=\"gripper\" size=\"0.01\"/>\n";
  x += indent + "</body>\n";
  for (int i = N - 1; i >= 0; --i) {
    indent.resize(indent.size() - 2);
    x += indent + "</body>\n";
  }
  x += "    </body>\n  </worldbody>\n</mujoco>\n";
  return x;
}

}  // namespace sim
}  // namespace aeromanip
