// The one clip-and-rescale (policy/action_scaling.hpp): hand-computed values, the non-finite rule
// (a vector with any NaN / Inf is refused as a whole), results always inside [low, high], and the
// two users, MlpPolicy::update() and decode_action(), giving bit-identical actions and the same
// hold-and-flag behaviour for the same network output.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/action_scaling.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;

TEMPLATE_TEST_CASE("clip_and_rescale: hand-computed values and flags", "[policy][action]", float,
                   double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 3, 1>;
  const V low(S(-2), S(0), S(-1)), high(S(4), S(10), S(-1));  // the last range is a point
  const V raw(S(0.5), S(-3), S(0.25));
  const ScaledAction<S, 3> a = clip_and_rescale<S, 3>(low, high, raw);
  CHECK(a.valid);
  CHECK(a.clipped);  // -3 clamps to -1
  CHECK(a.normalized(0) == S(0.5));
  CHECK(a.normalized(1) == S(-1));
  CHECK(a.physical(0) == S(2.5));  // 0.5 * 3 + 1, exact in binary
  CHECK(a.physical(1) == S(0));    // -1 -> low
  CHECK(a.physical(2) == S(-1));
  const ScaledAction<S, 3> b = clip_and_rescale<S, 3>(low, high, V(S(1), S(-1), S(0)));
  CHECK_FALSE(b.clipped);  // exactly +-1 is not clipping
  CHECK(b.physical(0) == S(4));
  CHECK(b.physical(1) == S(0));
}

TEMPLATE_TEST_CASE("clip_and_rescale: non-finite elements refuse the whole vector",
                   "[policy][action]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 3, 1>;
  const V low(S(-2), S(0), S(1)), high(S(4), S(10), S(3));
  const S specials[3] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                         -std::numeric_limits<S>::infinity()};
  for (S bad : specials) {
    for (int k = 0; k < 3; ++k) {
      V raw(S(0.5), S(0.5), S(0.5));
      raw(k) = bad;
      const ScaledAction<S, 3> a = clip_and_rescale<S, 3>(low, high, raw);
      CHECK_FALSE(a.valid);
      CHECK_FALSE(a.clipped);
      CHECK(a.normalized.isZero(0));
      CHECK(a.physical == V(S(1), S(5), S(2)));  // the centres
    }
  }
}

TEMPLATE_TEST_CASE("clip_and_rescale: always finite and inside the ranges", "[policy][action]",
                   float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 4, 1>;
  aeromanip_test::rng(11);
  for (int k = 0; k < 2000; ++k) {
    const V c = aeromanip_test::uniform_vector<S, 4>(S(-100), S(100));
    const V h = aeromanip_test::uniform_vector<S, 4>(S(0), S(50));
    const V low = c - h, high = c + h;
    V raw = aeromanip_test::uniform_vector<S, 4>(S(-3), S(3));
    if (k % 5 == 0) raw(k % 4) = std::numeric_limits<S>::max();
    const ScaledAction<S, 4> a = clip_and_rescale<S, 4>(low, high, raw);
    REQUIRE(a.valid);
    REQUIRE(((a.physical.array() >= low.array()) && (a.physical.array() <= high.array())).all());
    REQUIRE((a.normalized.array().abs() <= S(1)).all());
  }
}

TEMPLATE_TEST_CASE("MlpPolicy and decode_action share one clip, rescale and hold rule",
                   "[policy][action][mlp]", float, double) {
  using S = TestType;
  // A 10 -> 10 linear network mu = W x (W diagonal, entries 1.5), so the network output is known
  // exactly and the same vector can be given to decode_action.
  using Policy = MlpPolicy<S, Activation::kElu, 10, 10>;
  static Policy policy;
  S w[100] = {};
  S b[10] = {};
  for (int i = 0; i < 10; ++i) w[i * 10 + i] = S(1.5);
  policy.network().set_layer(0, w, b);
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> params = default_action_params(arm);
  double low[10], high[10];
  for (int i = 0; i < 10; ++i) {
    low[i] = double(params.low(i));
    high[i] = double(params.high(i));
  }
  REQUIRE(policy.scaling().set(low, high));
  policy.reset();
  aeromanip_test::rng(21);
  DecodedAction<S, 3> held = decode_action(params, Eigen::Matrix<S, 10, 1>::Zero().eval());
  for (int k = 0; k < 500; ++k) {
    typename Policy::InputVector o = aeromanip_test::uniform_vector<S, 10>(S(-1), S(1));
    if (k % 9 == 4) o(k % 10) = std::numeric_limits<S>::quiet_NaN();
    if (k % 9 == 7) o(k % 10) = std::numeric_limits<S>::max();  // 1.5 * max overflows to +inf
    const typename Policy::Output out = policy.update(o);
    const Eigen::Matrix<S, 10, 1> mu =
        o.allFinite() ? policy.mu(o)
                      : Eigen::Matrix<S, 10, 1>::Constant(std::numeric_limits<S>::quiet_NaN());
    const DecodedAction<S, 3> d = decode_action(params, mu, held);
    INFO("step " << k);
    REQUIRE(out.valid == d.valid);
    REQUIRE(out.valid == mu.allFinite());
    REQUIRE(out.action == d.physical);  // bit-identical: one function
    REQUIRE(out.clipped == d.normalized);
    REQUIRE(out.saturated == d.clipped);
    if (d.valid) held = d;
  }
}
