// Tests for control/allocation.hpp: effectiveness against hand-derived quad-X values, mixer /
// inverse round trip, saturation priorities, bad input.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "aeromanip/control/allocation.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

TEMPLATE_TEST_CASE("Quad-X effectiveness and round trip", "[allocation]", float, double) {
  using S = TestType;
  using V4 = Eigen::Matrix<S, 4, 1>;
  const auto plat = default_platform<S>();
  QuadXAllocator<S> a(allocator_params_from_platform(plat));
  REQUIRE(a.valid());
  const S d = plat.base.arm_length_m / std::sqrt(S(2));
  const S k = plat.rotor.kappa_m;
  // Hand-derived: rotor 0 front-right (d, -d) CCW: +T, tau_x = -d T, tau_y = -d T, tau_z = -k T.
  Eigen::Matrix<S, 4, 4> B;
  B << 1, 1, 1, 1,   //
      -d, d, d, -d,  //
      -d, d, -d, d,  //
      -k, -k, k, k;
  REQUIRE((a.effectiveness() - B).cwiseAbs().maxCoeff() <= tol<S>());
  REQUIRE((a.effectiveness() * a.effectiveness_inverse() - Eigen::Matrix<S, 4, 4>::Identity())
              .cwiseAbs()
              .maxCoeff() <= tol<S>());
  aeromanip_test::rng(21);
  for (int n = 0; n < 500; ++n) {
    // Random thrusts inside the limits -> wrench -> mixer must return them exactly (nothing
    // saturates because the inputs are feasible by construction).
    const V4 t = aeromanip_test::uniform_vector<S, 4>(plat.rotor.thrust_min_N + S(0.01),
                                                      plat.rotor.thrust_max_N - S(0.01));
    const V4 w = a.wrench_from_thrusts(t);
    aeromanip_test::AllocationGuard guard;
    const auto& r = a.allocate(w);
    REQUIRE(guard.count() == 0);
    REQUIRE(r.valid);
    REQUIRE_FALSE(r.saturated);
    // 16 N thrusts, cond(B) ~ 1/kappa ~ 60: tol * 16 * 60 round-off headroom.
    REQUIRE((r.thrust_N - t).cwiseAbs().maxCoeff() <= tol<S>() * S(1000));
    REQUIRE((r.wrench_achieved - w).cwiseAbs().maxCoeff() <= tol<S>() * S(100));
  }
}

TEMPLATE_TEST_CASE("Quad-X saturation priorities", "[allocation]", float, double) {
  using S = TestType;
  using V4 = Eigen::Matrix<S, 4, 1>;
  const auto plat = default_platform<S>();
  QuadXAllocator<S> a(allocator_params_from_platform(plat));
  const S lo = plat.rotor.thrust_min_N, hi = plat.rotor.thrust_max_N;
  const auto inside = [&](const V4& t) {
    return (t.array() >= lo - tol<S>()).all() && (t.array() <= hi + tol<S>()).all();
  };
  SECTION("yaw gives first: collective and roll/pitch kept exactly") {
    const V4 w(S(30), S(1.5), S(-1.0), S(2.0));  // 2 N m of yaw is far beyond ~0.5 N m available
    const auto& r = a.allocate(w);
    REQUIRE(r.yaw_reduced);
    REQUIRE_FALSE(r.rp_reduced);
    REQUIRE_FALSE(r.collective_shifted);
    REQUIRE(inside(r.thrust_N));
    REQUIRE(r.wrench_achieved(0) == Approx(w(0)).epsilon(S(10) * tol<S>()));
    REQUIRE(r.wrench_achieved(1) == Approx(w(1)).epsilon(S(10) * tol<S>()));
    REQUIRE(r.wrench_achieved(2) == Approx(w(2)).epsilon(S(10) * tol<S>()));
    REQUIRE(r.wrench_achieved(3) > S(0));
    REQUIRE(r.wrench_achieved(3) < w(3));
    // ... and it is the LARGEST feasible yaw: one rotor sits on a limit.
    const S gap = std::min((r.thrust_N.array() - lo).abs().minCoeff(),
                           (r.thrust_N.array() - hi).abs().minCoeff());
    REQUIRE(gap <= S(100) * tol<S>());
  }
  SECTION("roll/pitch before collective near full throttle") {
    const V4 w(S(62), S(1.0), S(0), S(0));  // 15.5 N average: roll needs headroom
    const auto& r = a.allocate(w);
    REQUIRE(r.collective_shifted);
    REQUIRE_FALSE(r.rp_reduced);
    REQUIRE(inside(r.thrust_N));
    REQUIRE(r.wrench_achieved(1) == Approx(w(1)).epsilon(S(10) * tol<S>()));
    REQUIRE(r.wrench_achieved(0) < w(0));
  }
  SECTION("infeasible roll/pitch is scaled, direction kept") {
    const V4 w(S(30), S(8), S(6), S(0));
    const auto& r = a.allocate(w);
    REQUIRE(r.rp_reduced);
    REQUIRE(inside(r.thrust_N));
    REQUIRE(r.wrench_achieved(1) / r.wrench_achieved(2) == Approx(S(8) / S(6)).epsilon(S(1e-4)));
  }
  SECTION("non-finite wrench holds the last good thrusts") {
    const auto good = a.allocate(V4(S(30), S(0.1), S(0), S(0))).thrust_N;
    const auto& r = a.allocate(V4(std::numeric_limits<S>::quiet_NaN(), S(0), S(0), S(0)));
    REQUIRE_FALSE(r.valid);
    REQUIRE(r.thrust_N == good);
    REQUIRE(a.allocate(V4(S(30), S(0), S(0), S(0))).valid);
  }
}
