// The asymmetric critic of learning/ppo.hpp (PpoConfig::privileged_size > 0): the critic gets the
// environment's privileged rows, aligned with the samples they describe, and a checkpoint carries
// their statistics.
//
// The task: every episode draws a hidden level c from U[0, 1]; each of its 20 steps pays c,
// whatever the action, and ends by its time limit (bootstrapped: not a terminal state). The
// observation is the step's phase t / 20, the privileged row is c. With the time-out bootstrap the
// true value of every state is c / (1 - gamma) = 10 c (gamma 0.9), so a critic that sees c can
// learn it exactly, while the best a critic without c can do is the mean, 5: its error is
// |c - 1/2| x 10, 2.5 on average. A privileged row that describes another environment leaves the
// critic as blind as the one without it; the test runs that broken case too.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "aeromanip/learning/checkpoint.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/sim/random.hpp"

namespace {

using namespace aeromanip;
using namespace aeromanip::learning;

class HiddenLevelEnv {
 public:
  using Matrix = BatchMatrix<float>;
  static constexpr int kSteps = 20;

  // shift > 0: privileged_observation() reports environment (e + shift) mod n (a broken feed).
  explicit HiddenLevelEnv(int n, int shift = 0)
      : n_(n), shift_(shift), c_(std::size_t(n), 0.f), t_(std::size_t(n), 0) {}
  int num_envs() const { return n_; }
  int observation_size() const { return 1; }
  int action_size() const { return 1; }

  void reset(std::uint64_t seed, Matrix& obs) {
    rng_.seed_with(seed);
    for (int e = 0; e < n_; ++e) {
      respawn(e);
      // Spread the time limits over the episode so each batch mixes all phases.
      t_[std::size_t(e)] = e % kSteps;
    }
    observe(obs);
  }
  void step(const Matrix&, EnvStep<float>& out) {
    for (int e = 0; e < n_; ++e) {
      out.reward(e) = c_[std::size_t(e)];
      out.terminated(e) = 0;
      out.truncated(e) = ++t_[std::size_t(e)] >= kSteps ? 1 : 0;
      if (out.truncated(e) != 0) respawn(e);
    }
    observe(out.obs);
  }
  void privileged_observation(Matrix& out) const {
    for (int e = 0; e < n_; ++e) out(0, e) = c_[std::size_t((e + shift_) % n_)];
  }

 private:
  void respawn(int e) {
    c_[std::size_t(e)] = rng_.uniform(0.f, 1.f);
    t_[std::size_t(e)] = 0;
  }
  void observe(Matrix& obs) const {
    for (int e = 0; e < n_; ++e) obs(0, e) = float(t_[std::size_t(e)]) / float(kSteps);
  }

  int n_, shift_;
  std::vector<float> c_;
  std::vector<int> t_;
  sim::Rng rng_;
};

constexpr int kEnvs = 64;

PpoConfig level_config(int privileged) {
  PpoConfig c;
  c.actor_hidden = {16};
  c.critic_hidden = {32, 32};
  c.horizon = 16;
  c.minibatch_size = 256;
  c.adam.lr = 1e-3;
  c.gamma = 0.9;
  c.seed = 5;
  c.privileged_size = privileged;
  return c;
}

// Mean |V - 10 c| over the last collection, c the level of each sample.
double value_error(const PpoTrainer<float>& tr, const BatchMatrix<float>& levels) {
  const auto& v = tr.batch_values();
  double sum = 0.0;
  for (Eigen::Index k = 0; k < v.size(); ++k)
    sum += std::abs(double(v(k)) - 10.0 * double(levels(0, k)));
  return sum / double(v.size());
}

}  // namespace

TEST_CASE("PPO asymmetric critic: the privileged rows reach the critic with their samples",
          "[learning][ppo]") {
  HiddenLevelEnv env_p(kEnvs), env_0(kEnvs), env_s(kEnvs, 1);
  PpoTrainer<float> with, without, shifted;
  REQUIRE(with.init(level_config(1), 1, 1, kEnvs));
  REQUIRE(without.init(level_config(0), 1, 1, kEnvs));
  REQUIRE(shifted.init(level_config(1), 1, 1, kEnvs));
  CHECK(with.privileged_size() == 1);
  CHECK(with.actor().inputs() == 1);   // the policy never sees the privileged row
  CHECK(with.critic().inputs() == 2);  // the critic sees observation and privileged row
  CHECK(without.critic().inputs() == 1);
  with.reset(env_p, 77);
  without.reset(env_0, 77);  // the same levels: all environments draw from seed 77
  shifted.reset(env_s, 77);
  for (int i = 0; i < 60; ++i) {
    (void)with.iterate(env_p);
    (void)without.iterate(env_0);
    (void)shifted.iterate(env_s);
  }
  // The same seeds give the three trainers the same levels (nothing the trainers do feeds back
  // into them); the batch's privileged rows of the first are the levels of every sample.
  const BatchMatrix<float>& levels = with.batch_privileged();
  REQUIRE(levels.rows() == 1);
  REQUIRE(levels.cols() == with.batch_size());
  CHECK(levels.minCoeff() >= 0.f);
  CHECK(levels.maxCoeff() <= 1.f);
  const double err_with = value_error(with, levels);
  const double err_without = value_error(without, levels);
  const double err_shifted = value_error(shifted, levels);
  std::printf(
      "hidden-level task: mean |V - 10 c| %.3f with the privileged critic, %.3f without, %.3f "
      "with the rows of the neighbouring environment\n",
      err_with, err_without, err_shifted);
  // Blind, the critic can do no better than the mean (2.5 expected); one that is handed each
  // sample's own c learns it (the bound is a fifth of the blind error, measured 0.03).
  CHECK(err_without > 1.5);
  CHECK(err_shifted > 1.5);
  CHECK(err_with < 0.5);
  CHECK(with.privileged_statistics().size() == 1);
  CHECK(std::abs(with.privileged_statistics().mean()(0) - 0.5) < 0.05);

  SECTION("check_environment tells which environments fit") {
    CHECK(with.check_environment(env_p) == nullptr);
    CHECK(without.check_environment(env_0) == nullptr);
    PpoTrainer<float> wide;  // two privileged rows for an environment that reports one
    REQUIRE(wide.init(level_config(2), 1, 1, kEnvs));
    CHECK(wide.check_environment(env_p) != nullptr);
    HiddenLevelEnv fewer(kEnvs / 2);
    CHECK(with.check_environment(fewer) != nullptr);
    // An environment without privileged_observation() cannot feed an asymmetric critic.
    struct Blind {
      int num_envs() const { return kEnvs; }
      int observation_size() const { return 1; }
      int action_size() const { return 1; }
    } blind_env;
    CHECK(with.check_environment(blind_env) != nullptr);
    CHECK(without.check_environment(blind_env) == nullptr);
  }

  SECTION("a checkpoint carries the privileged statistics, and sizes must agree") {
    const std::string path = "test_ppo_privileged_checkpoint.bin";
    const std::string path0 = "test_ppo_privileged_checkpoint0.bin";
    REQUIRE(save_checkpoint(path, with));
    REQUIRE(save_checkpoint(path0, without));
    PpoTrainer<float> back;
    REQUIRE(back.init(level_config(1), 1, 1, kEnvs));
    REQUIRE(load_checkpoint(path, back) == nullptr);
    CHECK(back.parameters() == with.parameters());
    CHECK(back.privileged_statistics().mean() == with.privileged_statistics().mean());
    CHECK(back.privileged_statistics().var() == with.privileged_statistics().var());
    CHECK(back.privileged_statistics().count() == with.privileged_statistics().count());
    CHECK(back.observation_statistics().mean() == with.observation_statistics().mean());
    CHECK(back.iteration() == with.iteration());
    PpoTrainer<float> blind;
    REQUIRE(blind.init(level_config(0), 1, 1, kEnvs));
    CHECK(load_checkpoint(path, blind) != nullptr);  // privileged checkpoint, trainer without
    CHECK(load_checkpoint(path0, blind) == nullptr);
    CHECK(load_checkpoint(path0, back) != nullptr);  // the other way round
    // A truncated version-2 file (cut inside the privileged statistics, and inside the header)
    // is refused.
    std::FILE* f = std::fopen(path.c_str(), "rb");
    REQUIRE(f != nullptr);
    std::vector<char> bytes(1 << 20);
    const std::size_t n = std::fread(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
    REQUIRE(n > 64);
    for (const std::size_t keep : {n - 4, std::size_t(30)}) {
      f = std::fopen(path.c_str(), "wb");
      REQUIRE(f != nullptr);
      REQUIRE(std::fwrite(bytes.data(), 1, keep, f) == keep);
      std::fclose(f);
      PpoTrainer<float> cut;
      REQUIRE(cut.init(level_config(1), 1, 1, kEnvs));
      CHECK(load_checkpoint(path, cut) != nullptr);
    }
    std::remove(path.c_str());
    std::remove(path0.c_str());
  }
}

TEST_CASE("PPO: frozen input statistics stay as they are until released", "[learning][ppo]") {
  HiddenLevelEnv env(kEnvs);
  PpoTrainer<float> tr;
  REQUIRE(tr.init(level_config(1), 1, 1, kEnvs));
  tr.reset(env, 9);
  (void)tr.iterate(env);
  CHECK_FALSE(tr.input_statistics_frozen());
  tr.set_input_statistics_frozen(true);
  CHECK(tr.input_statistics_frozen());
  const RunningMeanStd obs = tr.observation_statistics(), priv = tr.privileged_statistics(),
                       val = tr.value_statistics();
  const PpoTrainer<float>::Vector before = tr.parameters();
  for (int i = 0; i < 2; ++i) (void)tr.iterate(env);
  CHECK(tr.parameters() != before);  // training goes on
  CHECK(tr.observation_statistics().count() == obs.count());
  CHECK(tr.observation_statistics().mean() == obs.mean());
  CHECK(tr.observation_statistics().var() == obs.var());
  CHECK(tr.privileged_statistics().count() == priv.count());
  CHECK(tr.privileged_statistics().mean() == priv.mean());
  CHECK(tr.value_statistics().count() > val.count());  // the value statistics are not inputs
  tr.set_input_statistics_frozen(false);
  (void)tr.iterate(env);
  CHECK(tr.observation_statistics().count() > obs.count());
  CHECK(tr.privileged_statistics().count() > priv.count());
}

TEST_CASE("PPO: rollout threads split the network passes, not the results", "[learning][ppo]") {
  // The same training with the rollout's network passes in 1, 2 and 3 column blocks (64
  // environments: blocks of 32 / 21-22 columns), with and without privileged critic inputs:
  // parameters, collected values and returns bit for bit equal after three iterations (Eigen's
  // GEMM; a BLAS may differ in the last bits between block widths, see PpoConfig).
  for (const int privileged : {0, 1}) {
    DYNAMIC_SECTION("privileged rows " << privileged) {
      std::vector<BatchVector<float>> params, values, returns;
      for (const int threads : {1, 2, 3}) {
        PpoConfig c = level_config(privileged);
        c.rollout_threads = threads;
        HiddenLevelEnv env(kEnvs);
        PpoTrainer<float> tr;
        REQUIRE(tr.init(c, 1, 1, kEnvs));
        tr.reset(env, 77);
        for (int i = 0; i < 3; ++i) (void)tr.iterate(env);
        params.push_back(tr.parameters());
        values.push_back(tr.batch_values());
        returns.push_back(tr.batch_returns());
      }
      for (std::size_t k = 1; k < params.size(); ++k) {
        CHECK(params[k] == params[0]);
        CHECK(values[k] == values[0]);
        CHECK(returns[k] == returns[0]);
      }
    }
  }
  PpoConfig bad = level_config(0);
  bad.rollout_threads = 0;
  CHECK_FALSE(bad.valid());
}
