// pose_demo: composes geometry and kinematics of the default platform. The base hovers at 1 m,
// yawed by 30 degrees and slightly pitched; the arm sweeps through a few configurations and the
// demo prints the gripper pose, its twist under a base rotation, and the goal-pose error of the
// paper's reward (position error and geodesic angle) against a fixed goal.
#include <CLI/CLI.hpp>
#include <aeromanip/aeromanip.hpp>
#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{
      "pose_demo: gripper pose, twist and goal-pose error of the default platform for a few arm "
      "configurations"};
  CLI11_PARSE(app, argc, argv);
  using namespace aeromanip;
  const auto platform = default_platform<double>();
  if (!platform.valid()) {
    std::fprintf(stderr, "default platform is invalid\n");
    return 1;
  }
  const double deg = kPi<double> / 180.0;
  const SE3d T_WB(rotation_from_euler_zyx(Eigen::Vector3d(0.0, 5.0 * deg, 30.0 * deg)),
                  Eigen::Vector3d(0.0, 0.0, 1.0));
  const SE3d T_WG(rotation_from_euler_zyx(Eigen::Vector3d(10.0 * deg, 20.0 * deg, 30.0 * deg)),
                  Eigen::Vector3d(0.30, 0.17, 0.80));
  const Eigen::Vector3d v_WB(0.2, 0.0, 0.0), omega_B(0.0, 0.0, 0.5);
  const Eigen::Vector3d q_dot(0.3, -0.2, 0.1);

  std::printf("aeromanip pose_demo: default platform, %.2f kg, arm reach %.2f m\n",
              platform.total_mass_kg(), 0.13 + 0.13 + 0.10);
  std::printf(
      "base at (0, 0, 1) m, rpy = (0, 5, 30) deg; goal p = (0.30, 0.17, 0.80) m, "
      "rpy = (10, 20, 30) deg\n\n");
  std::printf("%-22s %-26s %-22s %-22s %8s %8s\n", "q [deg]", "p_WE [m]", "rpy_WE [deg]",
              "v_WE [m/s]", "|e_p| m", "e_R deg");
  const double configs[][3] = {{0, 0, 0}, {30, 0, 0}, {30, 30, 10}, {45, -20, -10}, {20, 15, 10}};
  for (const auto& c : configs) {
    const Eigen::Vector3d q(c[0] * deg, c[1] * deg, c[2] * deg);
    const auto f = forward_kinematics(platform.arm, T_WB, q);
    const auto tw = end_effector_twist(f, v_WB, omega_B, q_dot);
    const Eigen::Vector3d rpy = euler_zyx_from_rotation(f.T_WE.rotation()) / deg;
    const auto e = pose_error(f.T_WE, T_WG);
    const Eigen::Vector3d& p = f.T_WE.translation();
    std::printf(
        "(%5.1f %5.1f %5.1f)    (%6.3f %6.3f %6.3f)     (%5.1f %5.1f %6.1f)    "
        "(%5.2f %5.2f %5.2f)   %8.3f %8.2f\n",
        c[0], c[1], c[2], p.x(), p.y(), p.z(), rpy.x(), rpy.y(), rpy.z(), tw.v_WE.x(), tw.v_WE.y(),
        tw.v_WE.z(), e.position_norm, e.angle / deg);
  }
  return 0;
}
