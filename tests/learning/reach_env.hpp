#pragma once
// A small batched task for the PPO tests: 2-D double-integrator reach with randomised goals.
// State per environment: position p, velocity v (m, m/s); goal g uniform in [-1, 1]^2, start p
// uniform in [-1, 1]^2 at rest. Action a in [-1, 1]^2 commands the acceleration 2 a (m/s^2),
// integrated with semi-implicit Euler at dt = 0.1 s. Observation (g - p, v). Reward per step
// exp(-|g - p|) in (0, 1]. An episode is terminated when |g - p| > 4 m and truncated after 50
// steps (a time limit, not a terminal state). Environments reset themselves.
#include <cmath>
#include <cstdint>
#include <vector>

#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/sim/random.hpp"

namespace learning_test {

template <typename Scalar>
class ReachEnv {
 public:
  using Matrix = aeromanip::learning::BatchMatrix<Scalar>;
  static constexpr int kSteps = 50;

  explicit ReachEnv(int n) : n_(n), p_(2, n), v_(2, n), g_(2, n), t_(std::size_t(n), 0) {}

  int num_envs() const { return n_; }
  int observation_size() const { return 4; }
  int action_size() const { return 2; }

  void reset(std::uint64_t seed, Matrix& obs) {
    rng_.seed_with(seed);
    for (int e = 0; e < n_; ++e) respawn(e);
    observe(obs);
  }

  void step(const Matrix& a, aeromanip::learning::EnvStep<Scalar>& out) {
    const Scalar dt = Scalar(0.1);
    for (int e = 0; e < n_; ++e) {
      v_.col(e) += dt * Scalar(2) * a.col(e);
      p_.col(e) += dt * v_.col(e);
      ++t_[std::size_t(e)];
      const Scalar d = (g_.col(e) - p_.col(e)).norm();
      using std::exp;
      out.reward(e) = exp(-d);
      out.terminated(e) = d > Scalar(4) ? 1 : 0;
      out.truncated(e) = (out.terminated(e) == 0 && t_[std::size_t(e)] >= kSteps) ? 1 : 0;
      if (out.terminated(e) != 0 || out.truncated(e) != 0) respawn(e);
    }
    observe(out.obs);
  }

 private:
  void respawn(int e) {
    for (int i = 0; i < 2; ++i) {
      p_(i, e) = rng_.uniform(Scalar(-1), Scalar(1));
      g_(i, e) = rng_.uniform(Scalar(-1), Scalar(1));
      v_(i, e) = Scalar(0);
    }
    t_[std::size_t(e)] = 0;
  }
  void observe(Matrix& obs) const {
    obs.topRows(2) = g_ - p_;
    obs.bottomRows(2) = v_;
  }

  int n_;
  Matrix p_, v_, g_;
  std::vector<int> t_;
  aeromanip::sim::Rng rng_;
};

/// Mean undiscounted return of one full episode per environment, acting with clamp(mu, -1, 1)
/// of `policy(obs, mu)` (a callable), from goals drawn with `seed`.
template <typename Scalar, class Policy>
double evaluate_reach(int n, std::uint64_t seed, Policy&& policy) {
  ReachEnv<Scalar> env(n);
  aeromanip::learning::EnvStep<Scalar> s;
  s.obs.setZero(4, n);
  s.reward.setZero(n);
  s.terminated.setZero(n);
  s.truncated.setZero(n);
  env.reset(seed, s.obs);
  std::vector<double> ret(std::size_t(n), 0.0);
  std::vector<bool> running(std::size_t(n), true);
  aeromanip::learning::BatchMatrix<Scalar> mu(2, n), a(2, n);
  for (int t = 0; t < ReachEnv<Scalar>::kSteps; ++t) {
    policy(s.obs, mu);
    a = mu.cwiseMax(Scalar(-1)).cwiseMin(Scalar(1));
    env.step(a, s);
    for (int e = 0; e < n; ++e) {
      if (!running[std::size_t(e)]) continue;
      ret[std::size_t(e)] += double(s.reward(e));
      if (s.terminated(e) != 0 || s.truncated(e) != 0) running[std::size_t(e)] = false;
    }
  }
  double sum = 0.0;
  for (double r : ret) sum += r;
  return sum / n;
}

}  // namespace learning_test
