// The default platform: valid, the documented masses and geometry, hover feasible, and bad
// parameters rejected by valid().
#include <catch2/catch.hpp>

#include "aeromanip/kinematics/platform.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;

TEMPLATE_TEST_CASE("default platform matches docs/vehicle.md", "[platform]", float, double) {
  using S = TestType;
  const auto p = default_platform<S>();
  REQUIRE(p.valid());
  CHECK(p.total_mass_kg() == Approx(S(3.0)).epsilon(1e-6));  // paper: ~3.0 kg all-up
  for (std::size_t i = 0; i < 4; ++i) {
    const Vector3<S>& r = p.rotor_position_B[i];
    CHECK(std::hypot(r.x(), r.y()) == Approx(p.base.arm_length_m));
    CHECK(r.z() == Approx(p.base.rotor_z_offset_m));
  }
  // PX4 quad-X numbering: 0 front-right, 1 rear-left, 2 front-left, 3 rear-right (FLU: y left)
  CHECK((p.rotor_position_B[0].x() > 0 && p.rotor_position_B[0].y() < 0));
  CHECK((p.rotor_position_B[1].x() < 0 && p.rotor_position_B[1].y() > 0));
  CHECK((p.rotor_position_B[2].x() > 0 && p.rotor_position_B[2].y() > 0));
  CHECK((p.rotor_position_B[3].x() < 0 && p.rotor_position_B[3].y() < 0));
  // diagonal pairs spin the same way; the four reaction torques cancel at equal thrust
  CHECK(p.rotor_yaw_sign[0] == p.rotor_yaw_sign[1]);
  CHECK(p.rotor_yaw_sign[2] == p.rotor_yaw_sign[3]);
  CHECK(p.rotor_yaw_sign[0] + p.rotor_yaw_sign[1] + p.rotor_yaw_sign[2] + p.rotor_yaw_sign[3] ==
        S(0));
  // 13" props do not overlap: adjacent hub distance >= prop diameter
  CHECK((p.rotor_position_B[0] - p.rotor_position_B[2]).norm() >= p.rotor.prop_diameter_m);
  // hover with the heaviest paper payload (0.5 kg) is inside the thrust range with margin
  const S hover = (p.total_mass_kg() + S(0.5)) * kGravity<S> / S(4);
  CHECK(hover > p.rotor.thrust_min_N);
  CHECK(hover < S(0.6) * p.rotor.thrust_max_N);
  // thrust_max consistent with kT * omega_max^2 (within 1 %)
  CHECK(p.rotor.kT_N_per_rad2_s2 * p.rotor.omega_max_rad_s * p.rotor.omega_max_rad_s ==
        Approx(p.rotor.thrust_max_N).epsilon(0.01));
}

TEMPLATE_TEST_CASE("invalid platform parameters are rejected", "[platform]", float, double) {
  using S = TestType;
  const auto good = default_platform<S>();
  auto p = good;
  p.base.mass_kg = S(-1);
  CHECK_FALSE(p.valid());
  p = good;
  p.base.inertia_kgm2(1, 1) = S(0);
  CHECK_FALSE(p.valid());
  p = good;
  p.rotor.thrust_min_N = p.rotor.thrust_max_N;
  CHECK_FALSE(p.valid());
  p = good;
  p.rotor.tau_up_s = S(0);
  CHECK_FALSE(p.valid());
  p = good;
  p.rotor_yaw_sign[2] = S(0.5);
  CHECK_FALSE(p.valid());
  p = good;
  p.joint_actuators[1].damping_Nms_per_rad = S(-0.1);
  CHECK_FALSE(p.valid());
  p = good;
  p.arm.joints[0].link.mass_kg = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(p.valid());
  p = good;
  p.base.arm_length_m = S(0);
  CHECK_FALSE(p.valid());
}
