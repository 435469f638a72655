// Tests for filters/: low-pass responses against closed forms, steady-state reset, NaN
// rejection; delay line semantics; backward difference and filtered derivative.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "aeromanip/filters/delay_line.hpp"
#include "aeromanip/filters/differentiator.hpp"
#include "aeromanip/filters/low_pass.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

namespace {
// Steady-state amplitude of the filter's response to sin(2 pi f t), sampled at dt.
template <typename F, typename S>
double steady_gain(F& f, double freq_Hz, double dt) {
  using V = Eigen::Matrix<S, 1, 1>;
  f.reset();
  double amp = 0;
  const int n = static_cast<int>(20.0 / (freq_Hz * dt));  // 20 periods, keep the last 5
  for (int k = 0; k < n; ++k) {
    f.update(V(static_cast<S>(std::sin(2 * kPi<double> * freq_Hz * k * dt))));
    if (k > n * 3 / 4) amp = std::max(amp, std::abs(static_cast<double>(f.output()(0))));
  }
  return amp;
}
}  // namespace

TEMPLATE_TEST_CASE("Butterworth2 low-pass: DC gain 1, -3 dB at the cutoff, -40 dB/decade",
                   "[filters]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 1, 1>;
  Butterworth2LowPass<S, 1> f;
  const double dt = 1.0 / 300;
  REQUIRE(f.configure(S(15), static_cast<S>(dt)));
  // Pre-warped bilinear: |H| at the cutoff is exactly 1/sqrt(2); peak sampling of a 20 Hz-ish
  // sine at 300 Hz under-reads the amplitude by at most 1 - cos(pi f dt) ~ 1 %.
  REQUIRE(steady_gain<decltype(f), S>(f, 15.0, dt) == Approx(1 / std::sqrt(2.0)).epsilon(0.015));
  REQUIRE(steady_gain<decltype(f), S>(f, 0.5, dt) == Approx(1.0).epsilon(0.002));
  // One decade above: (fc/f)^2 = 0.01 in the analogue prototype; the bilinear zero at Nyquist
  // makes the digital one smaller still at 150 Hz, so check 60 Hz against the analogue bound.
  REQUIRE(steady_gain<decltype(f), S>(f, 60.0, dt) < 0.08);
  SECTION("reset(x) is the steady state for x") {
    f.reset(V(S(3)));
    for (int k = 0; k < 50; ++k) {
      f.update(V(S(3)));
      REQUIRE(f.output()(0) == Approx(S(3)).epsilon(S(10) * tol<S>()));
    }
  }
  SECTION("NaN is rejected, state kept") {
    f.reset(V(S(1)));
    REQUIRE_FALSE(f.update(V(std::numeric_limits<S>::quiet_NaN())));
    REQUIRE(f.output()(0) == S(1));
  }
  SECTION("cutoff 0 is a pass-through; bad dt is reported") {
    REQUIRE(f.configure(S(0), static_cast<S>(dt)));
    f.update(V(S(7)));
    REQUIRE(f.output()(0) == S(7));
    REQUIRE_FALSE(f.configure(S(10), S(0)));
    REQUIRE_FALSE(f.configure(S(1000), static_cast<S>(dt)));  // clamped below Nyquist
  }
}

TEMPLATE_TEST_CASE("First-order low-pass is the exact ZOH step response", "[filters]", float,
                   double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  FirstOrderLowPass<S, 2> f;
  const S dt = S(0.01), fc = S(2);
  REQUIRE(f.configure(fc, dt));
  f.reset();
  aeromanip_test::AllocationGuard guard;
  for (int k = 1; k <= 100; ++k) {
    f.update(V(S(1), S(-2)));
    const double ref = 1 - std::exp(-2 * kPi<double> * 2.0 * 0.01 * k);
    REQUIRE(static_cast<double>(f.output()(0)) == Approx(ref).margin(1e-5));
    REQUIRE(static_cast<double>(f.output()(1)) == Approx(-2 * ref).margin(2e-5));
  }
  REQUIRE(guard.count() == 0);
  LowPass<S, 2> g;
  g.configure(LowPassKind::kFirstOrder, fc, dt);
  g.reset();
  g.update(V(S(1), S(1)));
  REQUIRE(g.output()(0) == Approx(S(1) - std::exp(-S(2) * kPi<S> * fc * dt)));
}

TEMPLATE_TEST_CASE("Delay line returns the sample pushed d pushes ago, never a NaN", "[filters]",
                   float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  DelayLine<S, 2, 4> d;
  d.reset();
  REQUIRE_FALSE(d.has(0));
  REQUIRE(d.at(0).isZero());
  for (int k = 0; k < 10; ++k) REQUIRE(d.push(V(S(k), S(-k))));
  REQUIRE(d.size() == 4);
  for (int j = 0; j < 4; ++j) REQUIRE(d.at(j)(0) == S(9 - j));
  REQUIRE_FALSE(d.has(4));
  REQUIRE_FALSE(d.push(V(std::numeric_limits<S>::quiet_NaN(), S(0))));
  REQUIRE_FALSE(d.push(V(S(0), std::numeric_limits<S>::infinity())));
  REQUIRE(d.at(0)(0) == S(9));
  d.reset();
  REQUIRE(d.size() == 0);
}

TEMPLATE_TEST_CASE("Backward difference and filtered derivative", "[filters]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 1, 1>;
  BackwardDifference<S, 1> d;
  d.reset();
  REQUIRE(d.update(V(S(5)), S(0.1)));
  REQUIRE_FALSE(d.valid());
  REQUIRE(d.derivative()(0) == S(0));  // no spike from the missing history
  REQUIRE(d.update(V(S(5.5)), S(0.1)));
  REQUIRE(d.valid());
  REQUIRE(d.derivative()(0) == Approx(S(5)));
  REQUIRE_FALSE(d.update(V(S(1)), S(0)));
  REQUIRE_FALSE(d.update(V(std::numeric_limits<S>::quiet_NaN()), S(0.1)));
  REQUIRE(d.derivative()(0) == Approx(S(5)));
  d.restart();
  REQUIRE_FALSE(d.valid());

  // A ramp of slope 2 sampled every 10 ms: the filtered derivative converges to 2.
  FilteredDerivative<S, 1> fd;
  fd.configure(LowPassKind::kFirstOrder, S(10), S(0.01));
  fd.reset();
  for (int k = 0; k < 200; ++k) fd.update(V(S(2) * S(0.01) * static_cast<S>(k)), S(0.01));
  REQUIRE(fd.derivative()(0) == Approx(S(2)).epsilon(S(1e-4)));
}
