// PPO losses and every gradient (actor weights and biases through the batched MLP, log-std,
// critic) against PyTorch autograd on the same weights and minibatch (tests/data/learning,
// make_fixtures.py), then against central differences in double; the gradient-norm clipping
// against torch.nn.utils.clip_grad_norm_.
//
// Round-off bound for the comparison with PyTorch. Both sides evaluate the same real function
// in the same precision with different summation orders. The longest chain is a weight gradient:
// a forward pass through 3 layers (dot products of <= 16 terms), the loss, a backward pass
// through 3 layers and a sum over the 48 samples, i.e. at most K = 6 * (48 + 16) = 384 rounded
// operations per path. With unit round-off u, each side is within gamma_K * S of the exact value
// (Higham, Accuracy and Stability, 3.1), where S is the sum of the absolute values of the terms;
// on this data S is below 20 times the largest gradient entry g_max (inputs |x| <= 5, weights
// scaled by at most 4 / sqrt(12), ratios within [0.5, 2]). Hence
//   |ours - torch| <= 2 * gamma_K * 20 * g_max  ~=  1.5e4 u g_max
// = 1.7e-12 g_max in double and 9.2e-4 g_max in float (the loss values: the same with their own
// magnitude).
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "aeromanip/learning/adam.hpp"
#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/learning/ppo_loss.hpp"
#include "fixture.hpp"
#include "support/alloc_counter.hpp"

namespace {

using aeromanip::Activation;
using namespace aeromanip::learning;
using learning_test::batch;
using learning_test::vec;

template <typename Scalar>
double roundoff_bound(double scale) {
  const double u = double(std::numeric_limits<Scalar>::epsilon()) / 2.0;
  const double K = 384.0;
  const double gamma = K * u / (1.0 - K * u);
  return 2.0 * gamma * 20.0 * std::max(scale, 1e-300);
}

template <typename Scalar>
struct Case {
  using Matrix = BatchMatrix<Scalar>;
  using Vector = BatchVector<Scalar>;
  learning_test::Fixture f;
  BatchedMlp<Scalar> actor, critic;
  Vector params;
  Matrix x, actions, old_mu, old_sigma;
  Vector old_neglogp, old_values, adv, ret;
  PpoLossParams lp;
  int A = 0, n = 0;
  std::size_t actor_n = 0;

  explicit Case(const std::string& file) : f(learning_test::read_fixture(file)) {
    const auto sa = learning_test::ints(f.at("sizes_actor"));
    const auto sc = learning_test::ints(f.at("sizes_critic"));
    A = sa.back();
    x = batch<Scalar>(f.at("x"), sa.front());
    n = int(x.cols());
    REQUIRE(actor.init(sa, Activation::kElu, n));
    REQUIRE(critic.init(sc, Activation::kElu, n));
    actor_n = actor.parameter_count();
    params = vec<Scalar>(f.at("params"));
    REQUIRE(std::size_t(params.size()) == actor_n + std::size_t(A) + critic.parameter_count());
    actions = batch<Scalar>(f.at("actions"), A);
    old_mu = batch<Scalar>(f.at("old_mu"), A);
    old_sigma = batch<Scalar>(f.at("old_sigma"), A);
    old_neglogp = vec<Scalar>(f.at("old_neglogp"));
    old_values = vec<Scalar>(f.at("old_values"));
    adv = vec<Scalar>(f.at("advantages"));
    ret = vec<Scalar>(f.at("returns"));
    const auto& c = f.at("coefs");
    lp.e_clip = c[0];
    lp.critic_coef = c[1];
    lp.entropy_coef = c[2];
    lp.bounds_loss_coef = c[3];
    lp.soft_bound = c[4];
  }

  const Scalar* critic_params(const Vector& p) const { return p.data() + actor_n + A; }
  Eigen::Map<const Vector> log_std(const Vector& p) const {
    return Eigen::Map<const Vector>(p.data() + actor_n, A);
  }

  /// Losses for parameters p; with grad != nullptr also the full gradient.
  PpoLosses evaluate(const Vector& p, Vector* grad, Matrix* mu_out = nullptr,
                     Matrix* v_out = nullptr) {
    Matrix d_mu(A, n), d_v(1, n);
    Vector d_ls(A);
    const auto mu = actor.forward(p.data(), x);
    const auto v = critic.forward(critic_params(p), x);
    if (mu_out) *mu_out = mu;
    if (v_out) *v_out = v;
    const PpoLosses l = ppo_loss<Scalar>(lp, mu, log_std(p), v, actions, old_neglogp, old_values,
                                         adv, ret, old_mu, old_sigma, d_mu, d_ls, d_v);
    if (grad) {
      grad->setZero(p.size());
      actor.backward(p.data(), x, d_mu, grad->data());
      grad->segment(Eigen::Index(actor_n), A) = d_ls;
      critic.backward(critic_params(p), x, d_v, grad->data() + actor_n + A);
    }
    return l;
  }
};

template <typename Scalar>
void compare_with_torch(const std::string& file, EluKernel elu = EluKernel::kEigen) {
  Case<Scalar> c(file);
  REQUIRE(c.actor.set_elu_kernel(elu));
  REQUIRE(c.critic.set_elu_kernel(elu));
  for (const bool clip_value : {true, false}) {
    const std::string tag = clip_value ? "clip" : "noclip";
    DYNAMIC_SECTION("clip_value " << clip_value) {
      c.lp.clip_value = clip_value;
      BatchVector<Scalar> grad;
      BatchMatrix<Scalar> mu, v;
      const PpoLosses l = c.evaluate(c.params, &grad, &mu, &v);
      const auto& ref = c.f.at(tag + "_losses");
      const double got[] = {l.actor, l.critic, l.entropy, l.bounds, l.total, l.kl, l.clip_fraction};
      const char* names[] = {"actor", "critic", "entropy", "bounds", "total", "kl", "clip_frac"};
      for (int i = 0; i < 7; ++i) {
        INFO(names[i] << ": ours " << got[i] << " torch " << ref[std::size_t(i)]);
        CHECK(std::abs(got[i] - ref[std::size_t(i)]) <=
              roundoff_bound<Scalar>(std::max(1.0, std::abs(ref[std::size_t(i)]))));
      }
      // the case exercises every branch: clipped ratios and saturated means exist
      CHECK(ref[6] > 0.05);
      CHECK(ref[6] < 0.95);
      CHECK(l.bounds > 0.0);
      const Eigen::VectorXd g_ref = vec<double>(c.f.at(tag + "_grad"));
      const double g_max = g_ref.cwiseAbs().maxCoeff();
      const double err = (grad.template cast<double>() - g_ref).cwiseAbs().maxCoeff();
      INFO("max |grad - torch| = " << err << ", max |grad| = " << g_max);
      CHECK(err <= roundoff_bound<Scalar>(g_max));
      const Eigen::VectorXd mu_ref = vec<double>(c.f.at(tag + "_mu"));
      const Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>> mu_flat(mu.data(),
                                                                               mu.size());
      CHECK((mu_flat.template cast<double>() - mu_ref).cwiseAbs().maxCoeff() <=
            roundoff_bound<Scalar>(mu_ref.cwiseAbs().maxCoeff()));
      if (clip_value) {
        // torch.nn.utils.clip_grad_norm_ with max_norm = a quarter of the norm
        const auto& cn = c.f.at("clip_norm");
        BatchVector<Scalar> clipped = grad;
        const double norm = clip_gradient_norm(clipped.data(), std::size_t(clipped.size()), cn[1]);
        CHECK(std::abs(norm - cn[0]) <= roundoff_bound<Scalar>(cn[0]));
        const Eigen::VectorXd c_ref = vec<double>(c.f.at("clipped_grad"));
        CHECK((clipped.template cast<double>() - c_ref).cwiseAbs().maxCoeff() <=
              roundoff_bound<Scalar>(g_max));
        // below the threshold nothing changes
        BatchVector<Scalar> same = grad;
        clip_gradient_norm(same.data(), std::size_t(same.size()), 2.0 * cn[0]);
        CHECK(same == grad);
      }
    }
  }
}

}  // namespace

TEST_CASE("PPO losses and gradients equal PyTorch autograd (double)", "[learning][ppo_loss]") {
  compare_with_torch<double>("ppo_f64.bin");
}

TEST_CASE("PPO losses and gradients equal PyTorch autograd (float)", "[learning][ppo_loss]") {
  // with Eigen's ELU and, where this build and CPU have it, the run-time AVX2 kernel (its
  // 2^-23 + 2^-25 error per activation is far inside the bound's 9.2e-4 g_max)
  SECTION("Eigen's ELU") { compare_with_torch<float>("ppo_f32.bin", EluKernel::kEigen); }
  if (elu_kernel_available<float>(EluKernel::kAvx2)) {
    SECTION("AVX2 ELU") { compare_with_torch<float>("ppo_f32.bin", EluKernel::kAvx2); }
  }
}

TEST_CASE("PPO loss gradient equals central differences in double", "[learning][ppo_loss]") {
  // Central differences with step h: truncation h^2 |L'''| / 6 and round-off ~ u |L| / h; with
  // h = 1e-6, |L| ~ 1 and third derivatives O(10) that is ~2e-11 + 1e-10. A kink of max / clamp
  // within h of the point would break the difference: the data keeps every ratio and value
  // difference at least 1e-4 from its clip bound (checked below), far beyond h * |gradient|.
  // The third case makes the bounds term an L2 penalty on mu (soft bound 0, coefficient 0.05):
  // smooth, and large enough to dominate the actor's gradient where the surrogate is flat.
  Case<double> c("ppo_f64.bin");
  struct Setting {
    bool clip_value;
    double soft_bound, bounds_coef;
  };
  const double bound = c.lp.soft_bound, coef = c.lp.bounds_loss_coef;  // the fixture's
  for (const Setting st :
       {Setting{true, bound, coef}, Setting{false, bound, coef}, Setting{true, 0.0, 0.05}}) {
    const bool clip_value = st.clip_value;
    c.lp.clip_value = clip_value;
    c.lp.soft_bound = st.soft_bound;
    c.lp.bounds_loss_coef = st.bounds_coef;
    BatchVector<double> grad;
    BatchMatrix<double> mu, v;
    c.evaluate(c.params, &grad, &mu, &v);
    // distance of every kink from the evaluation point
    for (int j = 0; j < c.n; ++j) {
      double q = 0.0;
      for (int a = 0; a < c.A; ++a) {
        const double z = (c.actions(a, j) - mu(a, j)) / std::exp(c.log_std(c.params)(a));
        q += z * z;
      }
      const double nl = 0.5 * q + c.log_std(c.params).sum() + 0.5 * std::log(2 * M_PI) * c.A;
      const double r = std::exp(c.old_neglogp(j) - nl);
      CHECK(std::abs(std::abs(r - 1.0) - c.lp.e_clip) > 1e-4);
      CHECK(std::abs(std::abs(v(0, j) - c.old_values(j)) - c.lp.e_clip) > 1e-4);
    }
    const double h = 1e-6;
    double worst = 0.0;
    for (Eigen::Index i = 0; i < c.params.size(); ++i) {
      BatchVector<double> p = c.params;
      p(i) += h;
      const double lp = c.evaluate(p, nullptr).total;
      p(i) -= 2 * h;
      const double lm = c.evaluate(p, nullptr).total;
      const double fd = (lp - lm) / (2 * h);
      const double e = std::abs(fd - grad(i)) / (1.0 + std::abs(grad(i)));
      worst = std::max(worst, e);
    }
    INFO("clip_value " << clip_value << ", soft bound " << st.soft_bound
                       << ": worst relative difference " << worst);
    CHECK(worst < 1e-8);
  }
}

TEST_CASE("PPO loss: ablations change the actor gradient as designed", "[learning][ppo_loss]") {
  Case<double> c("ppo_f64.bin");
  BatchVector<double> g, g_flip, g_one;
  c.evaluate(c.params, &g);
  c.lp.fault = PpoFault::kRatioOne;
  c.evaluate(c.params, &g_one);
  c.lp.fault = PpoFault::kFlipAdvantageSign;
  c.evaluate(c.params, &g_flip);
  // the critic gradient does not depend on the surrogate
  const Eigen::Index k0 = Eigen::Index(c.actor_n) + c.A;
  CHECK((g.tail(g.size() - k0) - g_one.tail(g.size() - k0)).cwiseAbs().maxCoeff() == 0.0);
  // with ratio = 1 the actor gets only the bound-loss gradient: far smaller
  CHECK(g_one.head(Eigen::Index(c.actor_n)).norm() < 0.2 * g.head(Eigen::Index(c.actor_n)).norm());
  // a flipped advantage reverses the surrogate gradient direction
  CHECK(g_flip.head(Eigen::Index(c.actor_n)).dot(g.head(Eigen::Index(c.actor_n))) < 0.0);
}

TEST_CASE("PPO loss and backward do not allocate", "[learning][ppo_loss]") {
  Case<float> c("ppo_f32.bin");
  BatchMatrix<float> d_mu(c.A, c.n), d_v(1, c.n);
  BatchVector<float> d_ls(c.A), grad(c.params.size());
  c.evaluate(c.params, &grad);  // warm-up
  aeromanip_test::AllocationGuard guard;
  const auto mu = c.actor.forward(c.params.data(), c.x);
  const auto v = c.critic.forward(c.critic_params(c.params), c.x);
  ppo_loss<float>(c.lp, mu, c.log_std(c.params), v, c.actions, c.old_neglogp, c.old_values, c.adv,
                  c.ret, c.old_mu, c.old_sigma, d_mu, d_ls, d_v);
  c.actor.backward(c.params.data(), c.x, d_mu, grad.data());
  c.critic.backward(c.critic_params(c.params), c.x, d_v, grad.data() + c.actor_n + c.A);
  if (aeromanip_test::allocation_counting_enabled()) CHECK(guard.count() == 0);
}
