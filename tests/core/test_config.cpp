#include <catch2/catch.hpp>
#include <limits>

#include "aeromanip/core/config.hpp"

using namespace aeromanip;

TEMPLATE_TEST_CASE("constants have the documented values", "[core]", float, double) {
  using S = TestType;
  CHECK(kPi<S> == static_cast<S>(3.14159265358979323846));
  CHECK(kGravity<S> == static_cast<S>(9.80665));
  CHECK(small_angle_threshold<S>() * small_angle_threshold<S>() ==
        Approx(std::numeric_limits<S>::epsilon()).epsilon(1e-6));
}

TEMPLATE_TEST_CASE("clamp_finite keeps results inside the interval", "[core]", float, double) {
  using S = TestType;
  const S lo = S(-1), hi = S(2);
  CHECK(clamp_finite(S(0.5), lo, hi) == S(0.5));
  CHECK(clamp_finite(S(-3), lo, hi) == lo);
  CHECK(clamp_finite(S(3), lo, hi) == hi);
  CHECK(clamp_finite(std::numeric_limits<S>::quiet_NaN(), lo, hi) == lo);
  CHECK(clamp_finite(std::numeric_limits<S>::infinity(), lo, hi) == hi);
  CHECK(clamp_finite(-std::numeric_limits<S>::infinity(), lo, hi) == lo);
}

TEMPLATE_TEST_CASE("finiteness helpers", "[core]", float, double) {
  using S = TestType;
  Eigen::Matrix<S, 3, 1> v(S(1), S(2), S(3));
  CHECK(all_finite(v));
  v(1) = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(all_finite(v));
  v(1) = std::numeric_limits<S>::infinity();
  CHECK_FALSE(all_finite(v));
  CHECK(is_finite(S(1)));
  CHECK_FALSE(is_finite(std::numeric_limits<S>::quiet_NaN()));
}
