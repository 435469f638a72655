// ArmModel: validation of bad descriptions, length scaling (lengths x s, inertias x s^2, masses
// kept), limits, and the float cast.
#include <catch2/catch.hpp>

#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;

TEMPLATE_TEST_CASE("invalid arm descriptions are rejected", "[arm_model]", float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const ArmModel<S, 3> good = default_arm<S>();
  REQUIRE(good.valid());
  SECTION("non-positive or NaN mass") {
    auto a = good;
    a.joints[1].link.mass_kg = S(0);
    CHECK_FALSE(a.valid());
    a.joints[1].link.mass_kg = S(-0.1);
    CHECK_FALSE(a.valid());
    a.joints[1].link.mass_kg = nan;
    CHECK_FALSE(a.valid());
  }
  SECTION("inertia not positive definite, asymmetric, or violating the triangle inequality") {
    auto a = good;
    a.joints[0].link.inertia_com_kgm2(2, 2) = S(-1e-4);
    CHECK_FALSE(a.valid());
    a = good;
    a.joints[0].link.inertia_com_kgm2(0, 1) = S(1e-4);
    CHECK_FALSE(a.valid());
    a = good;
    a.joints[0].link.inertia_com_kgm2 = Vector3<S>(S(1e-4), S(1e-4), S(5e-4)).asDiagonal();
    CHECK_FALSE(a.valid());  // 1e-4 + 1e-4 < 5e-4: no rigid body has these principal moments
  }
  SECTION("axis not unit, limits unordered, bad transforms, bad scale") {
    auto a = good;
    a.joints[2].axis = Vector3<S>(S(1), S(1), S(0));
    CHECK_FALSE(a.valid());
    a = good;
    a.joints[2].lower_rad = S(1);
    a.joints[2].upper_rad = S(1);
    CHECK_FALSE(a.valid());
    a = good;
    a.T_last_E.rotation()(0, 0) = S(2);
    CHECK_FALSE(a.valid());
    a = good;
    a.T_B_mount.translation()(0) = nan;
    CHECK_FALSE(a.valid());
    a = good;
    a.length_scale = S(0);
    CHECK_FALSE(a.valid());
  }
}

TEMPLATE_TEST_CASE("scaled() scales lengths by s and inertias by s^2, keeps masses", "[arm_model]",
                   float, double) {
  using S = TestType;
  const ArmModel<S, 3> a = default_arm<S>();
  for (S s : {S(0.8), S(1.0), S(1.2)}) {
    const ArmModel<S, 3> b = a.scaled(s);
    REQUIRE(b.valid());
    CHECK(b.length_scale == Approx(s));
    CHECK(b.total_mass_kg() == Approx(a.total_mass_kg()));
    for (std::size_t i = 0; i < 3; ++i) {
      CHECK(b.joints[i].link.mass_kg == a.joints[i].link.mass_kg);
      CHECK_NEAR_MAT(b.joints[i].link.com_m, a.joints[i].link.com_m * s, 1e-7);
      CHECK_NEAR_MAT(b.joints[i].link.inertia_com_kgm2, a.joints[i].link.inertia_com_kgm2 * s * s,
                     1e-9);
    }
    // Geometric similarity: every frame's offset from the mount scales by s for any q.
    for (int k = 0; k < 100; ++k) {
      const Eigen::Matrix<S, 3, 1> q = aeromanip_test::uniform_vector<S, 3>(S(-1.5), S(1.5));
      const SE3<S> T_WB(aeromanip_test::random_quaternion<S>(),
                        aeromanip_test::uniform_vector<S, 3>(S(-1), S(1)));
      const auto fa = forward_kinematics(a, T_WB, q);
      const auto fb = forward_kinematics(b, T_WB, q);
      const Vector3<S> mount = (T_WB * a.T_B_mount).translation();
      CHECK_NEAR_MAT(Vector3<S>(fb.T_WE.translation() - mount),
                     Vector3<S>((fa.T_WE.translation() - mount) * s),
                     32 * aeromanip_test::tol<S>());
      CHECK_NEAR_MAT(fb.T_WE.rotation(), fa.T_WE.rotation(), 0);
    }
  }
  // Scale factors compose.
  CHECK(a.scaled(S(0.8)).scaled(S(1.25)).length_scale == Approx(S(1)));
}

TEMPLATE_TEST_CASE("joint limits: within_limits and clamp_to_limits", "[arm_model]", float,
                   double) {
  using S = TestType;
  const ArmModel<S, 3> a = default_arm<S>();
  using JV = typename ArmModel<S, 3>::JointVector;
  CHECK(a.within_limits(JV(S(0), S(1), S(-1))));
  CHECK_FALSE(a.within_limits(JV(S(1.6), S(0), S(0))));
  CHECK_FALSE(a.within_limits(JV(S(0), std::numeric_limits<S>::quiet_NaN(), S(0))));
  CHECK_FALSE(a.within_limits(Eigen::Matrix<S, Eigen::Dynamic, 1>::Zero(2)));
  const JV c = a.clamp_to_limits(JV(S(5), std::numeric_limits<S>::quiet_NaN(), S(-5)));
  CHECK(c(0) == a.joints[0].upper_rad);
  CHECK(c(1) == a.joints[1].lower_rad);
  CHECK(c(2) == a.joints[2].lower_rad);
}

TEST_CASE("ArmModel cast keeps the description", "[arm_model]") {
  const ArmModel<double, 3> d = default_arm<double>();
  const ArmModel<float, 3> f = d.cast<float>();
  REQUIRE(f.valid());
  const auto fd = forward_kinematics(d, SE3d(), Eigen::Vector3d(0.3, -0.2, 0.1));
  const auto ff = forward_kinematics(f, SE3f(), Eigen::Vector3f(0.3f, -0.2f, 0.1f));
  CHECK_NEAR_MAT(ff.T_WE.translation(), fd.T_WE.translation(), 1e-6);
}
