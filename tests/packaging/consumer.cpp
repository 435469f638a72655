// A downstream program: includes the umbrella header, runs forward kinematics of the default
// platform at q = 0 and checks the gripper position against the documented geometry; the
// control headers come with the umbrella.
#include <aeromanip/aeromanip.hpp>
#include <cmath>
#include <cstdio>

static_assert(aeromanip::is_inner_loop<aeromanip::DelayEstimatorController<double, 3>>::value,
              "the installed package exposes the paper's inner loop");

int main() {
  const auto platform = aeromanip::default_platform<double>();
  if (!platform.valid()) return 1;
  const auto f =
      aeromanip::forward_kinematics(platform.arm, aeromanip::SE3d(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d expected(0.13 + 0.13 + 0.10, 0.0, -0.08);
  const double err = (f.T_WE.translation() - expected).norm();
  std::printf("p_WE = (%.3f, %.3f, %.3f), error %.2e\n", f.T_WE.translation().x(),
              f.T_WE.translation().y(), f.T_WE.translation().z(), err);
  return (f.valid && err < 1e-12) ? 0 : 1;
}
