// Unit tests of policy/mlp.hpp with random networks against a naive double-precision reference,
// plus normalisation, clipping, status flags and heap-freedom of forward()/update().
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "aeromanip/policy/mlp.hpp"
#include "mlp_test_support.hpp"
#include "support/alloc_counter.hpp"

using aeromanip::Activation;
using aeromanip_test::AllocationGuard;

namespace {

// Random torch-like layers (uniform +-1/sqrt(in)) as MlpFileData (double, exactly representable
// in Scalar) so the reference and the bound helper can share them.
template <typename Scalar>
aeromanip::MlpFileData random_network(const std::vector<int>& sizes, double scale = 1.0) {
  aeromanip::MlpFileData d;
  d.sizes = sizes;
  d.dtype = sizeof(Scalar) == 4 ? aeromanip::MlpDtype::kFloat32 : aeromanip::MlpDtype::kFloat64;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    const double b = scale / std::sqrt(double(sizes[l]));
    std::vector<double> w(static_cast<std::size_t>(sizes[l] * sizes[l + 1]));
    std::vector<double> bias(static_cast<std::size_t>(sizes[l + 1]));
    for (auto& x : w) x = double(aeromanip_test::uniform<Scalar>(Scalar(-b), Scalar(b)));
    for (auto& x : bias) x = double(aeromanip_test::uniform<Scalar>(Scalar(-b), Scalar(b)));
    d.weights.push_back(w);
    d.biases.push_back(bias);
  }
  return d;
}

template <class Net>
void set_network(Net& net, const aeromanip::MlpFileData& d) {
  using S = typename Net::value_type;
  for (std::size_t l = 0; l < d.weights.size(); ++l) {
    std::vector<S> w(d.weights[l].begin(), d.weights[l].end());
    std::vector<S> b(d.biases[l].begin(), d.biases[l].end());
    REQUIRE(net.set_layer(int(l), w.data(), b.data()));
  }
}

// Naive double forward with activation `act` (reference).
std::vector<double> reference(const aeromanip::MlpFileData& d, std::vector<double> x,
                              Activation act) {
  for (std::size_t l = 0; l + 1 < d.sizes.size(); ++l) {
    const std::size_t K = std::size_t(d.sizes[l]), R = std::size_t(d.sizes[l + 1]);
    std::vector<double> y(R);
    for (std::size_t r = 0; r < R; ++r) {
      double s = d.biases[l][r];
      for (std::size_t k = 0; k < K; ++k) s += d.weights[l][r * K + k] * x[k];
      if (l + 2 < d.sizes.size()) {
        if (act == Activation::kElu) s = s > 0 ? s : std::expm1(s);
        if (act == Activation::kRelu) s = s > 0 ? s : 0.0;
        if (act == Activation::kTanh) s = std::tanh(s);
      }
      y[r] = s;
    }
    x = y;
  }
  return x;
}

template <class Net>
void check_against_reference(const Net& net, const aeromanip::MlpFileData& d, int samples) {
  using S = typename Net::value_type;
  for (int s = 0; s < samples; ++s) {
    typename Net::Input x = aeromanip_test::uniform_vector<S, Net::kInputs>(S(-5), S(5));
    std::vector<double> xd(static_cast<std::size_t>(Net::kInputs));
    for (int i = 0; i < Net::kInputs; ++i) xd[std::size_t(i)] = double(x(i));
    const std::vector<double> ref = reference(d, xd, Activation::kElu);
    const std::vector<double> bound = mlp_test::forward_error_bound<S>(d, xd);
    const typename Net::Output y = net.forward(x);
    for (int o = 0; o < Net::kOutputs; ++o) {
      INFO("sample " << s << " output " << o << " ours " << double(y(o)) << " ref "
                     << ref[std::size_t(o)] << " bound " << 2 * bound[std::size_t(o)]);
      // 2 e_L: our evaluation and the double reference each within e_L of the exact value.
      CHECK(std::abs(double(y(o)) - ref[std::size_t(o)]) <= 2.0 * bound[std::size_t(o)]);
    }
  }
}

}  // namespace

TEMPLATE_TEST_CASE("Mlp forward matches a naive double reference", "[policy][mlp]", float, double) {
  using S = TestType;
  aeromanip_test::rng(0x4d4c5031);
  SECTION("sizes that are not multiples of a panel: 33-40-20-10") {
    using Net = aeromanip::Mlp<S, Activation::kElu, 33, 40, 20, 10>;
    const auto d = random_network<S>({33, 40, 20, 10}, 3.0);
    Net net;
    set_network(net, d);
    check_against_reference(net, d, 20);
    // The panel layout is invisible through the accessors.
    for (int o = 0; o < 40; ++o) {
      for (int i = 0; i < 33; ++i) {
        REQUIRE(double(net.weight(0, o, i)) == d.weights[0][std::size_t(o * 33 + i)]);
      }
    }
    REQUIRE(double(net.bias(2, 9)) == d.biases[2][9]);
  }
  SECTION("the small actor 33-128-128-64-10") {
    using Net = aeromanip::Mlp<S, Activation::kElu, 33, 128, 128, 64, 10>;
    const auto d = random_network<S>({33, 128, 128, 64, 10}, 2.0);
    auto net = std::make_unique<Net>();
    set_network(*net, d);
    check_against_reference(*net, d, 20);
  }
  SECTION("narrow layers (interleaved accumulators) with input remainders: 33-9-3") {
    using Net = aeromanip::Mlp<S, Activation::kElu, 33, 9, 3>;
    const auto d = random_network<S>({33, 9, 3}, 3.0);
    Net net;
    set_network(net, d);
    check_against_reference(net, d, 20);
  }
  SECTION("one layer (linear map) and a single output") {
    using Net = aeromanip::Mlp<S, Activation::kElu, 7, 1>;
    const auto d = random_network<S>({7, 1});
    Net net;
    set_network(net, d);
    check_against_reference(net, d, 10);
    REQUIRE_FALSE(net.set_layer(1, nullptr, nullptr));  // only layer 0 exists
  }
}

TEMPLATE_TEST_CASE("Mlp hidden activations", "[policy][mlp]", float, double) {
  using S = TestType;
  // 1 -> 3 -> 1 with W0 = [1, 1, 1]^T, b0 = (-2, 0, 0.5), W1 = [1, 10, 100], b1 = 0: the output
  // 1 * f(x - 2) + 10 * f(x) + 100 * f(x + 0.5) exposes f at three points per input.
  const S w0[3] = {S(1), S(1), S(1)}, b0[3] = {S(-2), S(0), S(0.5)};
  const S w1[3] = {S(1), S(10), S(100)}, b1[1] = {S(0)};
  const auto expect = [](double x, double (*f)(double)) {
    return f(x - 2.0) + 10.0 * f(x) + 100.0 * f(x + 0.5);
  };
  const double tol = 400.0 * double(std::numeric_limits<S>::epsilon()) * 111.0;
  for (double x : {-3.0, -0.25, 0.0, 0.75, 3.0}) {
    typename aeromanip::Mlp<S, Activation::kElu, 1, 3, 1>::Input in;
    in(0) = S(x);
    aeromanip::Mlp<S, Activation::kElu, 1, 3, 1> elu;
    elu.set_layer(0, w0, b0);
    elu.set_layer(1, w1, b1);
    CHECK(double(elu.forward(in)(0)) ==
          Approx(expect(x, [](double v) { return v > 0 ? v : std::expm1(v); })).margin(tol));
    aeromanip::Mlp<S, Activation::kRelu, 1, 3, 1> relu;
    relu.set_layer(0, w0, b0);
    relu.set_layer(1, w1, b1);
    CHECK(double(relu.forward(in)(0)) ==
          Approx(expect(x, [](double v) { return v > 0 ? v : 0.0; })).margin(tol));
    aeromanip::Mlp<S, Activation::kTanh, 1, 3, 1> th;
    th.set_layer(0, w0, b0);
    th.set_layer(1, w1, b1);
    CHECK(double(th.forward(in)(0)) ==
          Approx(expect(x, [](double v) { return std::tanh(v); })).margin(tol));
    aeromanip::Mlp<S, Activation::kIdentity, 1, 3, 1> id;
    id.set_layer(0, w0, b0);
    id.set_layer(1, w1, b1);
    CHECK(double(id.forward(in)(0)) == Approx(expect(x, [](double v) { return v; })).margin(tol));
  }
}

TEMPLATE_TEST_CASE("Observation normaliser follows rl_games RunningMeanStd", "[policy][mlp]", float,
                   double) {
  using S = TestType;
  aeromanip::ObservationNormalizer<S, 4> n;
  const S x[4] = {S(1), S(-100), S(100), S(0.5)};
  S y[4];
  n.apply(x, y);  // default: pass-through
  for (int i = 0; i < 4; ++i) REQUIRE(y[i] == x[i]);
  const double mean[4] = {0.5, 0.0, 0.0, 0.5};
  const double var[4] = {4.0, 1.0, 1.0, 0.0};
  REQUIRE(n.set(mean, var));
  n.apply(x, y);
  // (1 - 0.5) / sqrt(4 + 1e-5); -100 and 100 clamp to -5 and 5; var 0: (0.5-0.5)/sqrt(1e-5) = 0.
  const S d0 = std::sqrt(S(4) + S(1e-5));
  CHECK(y[0] == (S(1) - S(0.5)) / d0);
  CHECK(y[1] == S(-5));
  CHECK(y[2] == S(5));
  CHECK(y[3] == S(0));
  CHECK(n.denominator(3) == std::sqrt(S(1e-5)));
  const double bad_var[4] = {1.0, -1.0, 1.0, 1.0};
  CHECK_FALSE(n.set(mean, bad_var));
  const double nan_mean[4] = {0.0, std::nan(""), 0.0, 0.0};
  CHECK_FALSE(n.set(nan_mean, var));
  CHECK_FALSE(n.set(mean, var, 0.0));
  CHECK(n.denominator(0) == d0);  // unchanged after rejected sets
}

TEMPLATE_TEST_CASE("MlpPolicy clips, rescales, flags and recovers", "[policy][mlp]", float,
                   double) {
  using S = TestType;
  // 2 -> 2 linear: mu = (3 x0, -0.5 x1) so x0 = 1 saturates and x1 stays inside.
  using Policy = aeromanip::MlpPolicy<S, Activation::kElu, 2, 2>;
  Policy p;
  const S w[4] = {S(3), S(0), S(0), S(-0.5)}, b[2] = {S(0), S(0)};
  p.network().set_layer(0, w, b);
  const double low[2] = {-2.0, 0.0}, high[2] = {4.0, 10.0};
  REQUIRE(p.scaling().set(low, high));
  p.reset();
  typename Policy::InputVector o(S(1), S(1));
  auto out = p.update(o);
  CHECK(out.valid);
  CHECK(out.saturated);
  CHECK(out.mu(0) == S(3));
  CHECK(out.clipped(0) == S(1));
  CHECK(out.action(0) == S(4));                           // +1 -> high
  CHECK(out.action(1) == Approx(S(-0.5) * S(5) + S(5)));  // -0.5 -> 2.5
  const typename Policy::ActionVector good = out.action;
  o(1) = std::numeric_limits<S>::quiet_NaN();
  out = p.update(o);
  CHECK_FALSE(out.valid);
  CHECK(out.action == good);  // last good action held
  CHECK(out.action.allFinite());
  o << S(-0.1), S(0);
  out = p.update(o);
  CHECK(out.valid);
  CHECK_FALSE(out.saturated);
  CHECK(out.action(0) == Approx(S(-0.3) * S(3) + S(1)));
  p.reset();
  o(0) = std::numeric_limits<S>::infinity();
  out = p.update(o);
  CHECK_FALSE(out.valid);
  CHECK(out.action(0) == S(1));  // centre of [-2, 4] after reset
  CHECK(out.action(1) == S(5));
  const double bad_low[2] = {1.0, 0.0}, bad_high[2] = {0.0, 1.0};
  CHECK_FALSE(p.scaling().set(bad_low, bad_high));
}

TEMPLATE_TEST_CASE("Paper actor: sizes, static storage, no heap in forward/update", "[policy][mlp]",
                   float, double) {
  using S = TestType;
  using Actor = aeromanip::PaperActor<S>;
  static_assert(Actor::Network::parameter_count() == 182922, "33-512-256-128-10 parameters");
  static_assert(Actor::Network::flops() == 364032, "2 FLOP per multiply-add");
  static_assert(alignof(Actor) >= 64, "weights are cache-line aligned");
  static Actor actor;  // ~0.75 MB (float): static storage, never the stack
  aeromanip_test::rng(77);
  const auto d = random_network<S>({33, 512, 256, 128, 10});
  set_network(actor.network(), d);
  typename Actor::InputVector o = aeromanip_test::uniform_vector<S, 33>(S(-2), S(2));
  typename Actor::ActionVector y;
  typename Actor::Output out{};
  {
    AllocationGuard guard;
    y = actor.network().forward(o);
    out = actor.update(o);
    REQUIRE(guard.count() == 0);
  }
  REQUIRE(out.valid);
  REQUIRE(out.mu == y);
  check_against_reference(actor.network(), d, 3);
}
