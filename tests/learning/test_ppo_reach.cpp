// The learning test: PPO on this core solves a 2-D double-integrator reach with randomised goals
// (reach_env.hpp) within a fixed budget, and the same budget does not suffice when the learner is
// broken (advantage sign flipped, or the ratio held at 1 so the surrogate has no gradient).
//
// Scale of the task: the return of a 50-step episode is sum exp(-|g - p|) <= 50. Holding still
// (mu = 0) earns about 19 on the evaluation goals, the untrained policy about the same; a policy
// that flies to the goal and stops there earns about 45 (it needs ~1 s to get there). The
// threshold, 30, is far above anything that does not steer to the goal and well below what a
// working learner reaches within the budget (docs/learning.md gives the measured curve).
#include <catch2/catch.hpp>
#include <cstdio>

#include "aeromanip/learning/ppo.hpp"
#include "reach_env.hpp"

namespace {

using namespace aeromanip::learning;

constexpr int kEnvs = 64;
constexpr int kIterations = 60;  // 60 * 64 * 32 = 122,880 samples
constexpr int kEvalEnvs = 256;
constexpr std::uint64_t kEvalSeed = 987654321;  // goals never used in training
constexpr double kThreshold = 30.0;

PpoConfig reach_config(PpoFault fault) {
  PpoConfig c;
  c.actor_hidden = {64, 64};
  c.critic_hidden = {64, 64};
  c.horizon = 32;
  c.minibatch_size = 512;
  c.mini_epochs = 4;
  c.adam.lr = 3e-4;
  c.loss.fault = fault;
  c.seed = 3;
  return c;
}

double eval_trainer(PpoTrainer<float>& tr) {
  return learning_test::evaluate_reach<float>(
      kEvalEnvs, kEvalSeed, [&tr](const BatchMatrix<float>& obs, BatchMatrix<float>& mu) {
        tr.deterministic_action(obs, mu);
      });
}

double train(PpoFault fault, int iterations, double* untrained = nullptr) {
  learning_test::ReachEnv<float> env(kEnvs);
  PpoTrainer<float> tr;
  REQUIRE(tr.init(reach_config(fault), 4, 2, kEnvs));
  if (untrained) *untrained = eval_trainer(tr);
  tr.reset(env, 12345);
  for (int i = 0; i < iterations; ++i) {
    const PpoIterationStats s = tr.iterate(env);
    REQUIRE(std::isfinite(s.actor_loss));
    REQUIRE(std::isfinite(s.critic_loss));
  }
  return eval_trainer(tr);
}

}  // namespace

TEST_CASE("PPO learns the reach task and broken learners do not", "[learning][ppo]") {
  const double still = learning_test::evaluate_reach<float>(
      kEvalEnvs, kEvalSeed,
      [](const BatchMatrix<float>&, BatchMatrix<float>& mu) { mu.setZero(); });
  double untrained = 0.0;
  const double trained = train(PpoFault::kNone, kIterations, &untrained);
  const double flipped = train(PpoFault::kFlipAdvantageSign, kIterations);
  const double ratio_one = train(PpoFault::kRatioOne, kIterations);
  std::printf(
      "reach returns: still %.2f, untrained %.2f, trained %.2f, flipped %.2f, ratio=1 %.2f\n",
      still, untrained, trained, flipped, ratio_one);
  CHECK(still < kThreshold);
  CHECK(untrained < kThreshold);
  CHECK(trained > kThreshold);
  CHECK(flipped < kThreshold);
  CHECK(ratio_one < kThreshold);
}

TEST_CASE("deterministic_action takes batches wider than the trainer's minibatch",
          "[learning][ppo]") {
  PpoConfig c = reach_config(PpoFault::kNone);
  c.horizon = 4;
  c.minibatch_size = 16;  // the trainer's buffers are 16 columns wide
  PpoTrainer<float> tr;
  REQUIRE(tr.init(c, 4, 2, 8));
  learning_test::ReachEnv<float> env(8);
  tr.reset(env, 5);
  tr.iterate(env);  // statistics and weights away from their initial values
  BatchMatrix<float> obs = BatchMatrix<float>::Random(4, 100);
  BatchMatrix<float> wide, slice;
  tr.deterministic_action(obs, wide);
  REQUIRE(wide.rows() == 2);
  REQUIRE(wide.cols() == 100);
  REQUIRE(wide.allFinite());
  // The same numbers as slices within the buffers' width (up to GEMM's summation order).
  for (Eigen::Index k0 = 0; k0 < 100; k0 += 10) {
    tr.deterministic_action(obs.middleCols(k0, 10), slice);
    for (Eigen::Index j = 0; j < 10; ++j)
      for (int i = 0; i < 2; ++i)
        CHECK(wide(i, k0 + j) == Approx(slice(i, j)).margin(1e-6).epsilon(1e-5));
  }
  tr.deterministic_action(obs.leftCols(0), slice);  // an empty batch is an empty answer
  CHECK(slice.cols() == 0);
}
