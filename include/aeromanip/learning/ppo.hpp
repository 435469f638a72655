#pragma once
// PPO driver (rl_games a2c_continuous): rollout buffer, rollout collection over a batched
// environment, and the minibatch update loop, on the maths of the other learning/ headers.
//
// Batched environment concept (E environments that reset themselves when an episode ends):
//   int num_envs() const; int observation_size() const; int action_size() const;
//   void reset(std::uint64_t seed, BatchMatrix<Scalar>& obs);            // obs: O x E
//   void step(const BatchMatrix<Scalar>& actions, EnvStep<Scalar>& out); // actions: A x E
// and, only for an asymmetric critic (PpoConfig::privileged_size = P > 0),
//   void privileged_observation(BatchMatrix<Scalar>& out) const;         // out: P x E
// which describes the states whose observations the last reset() or step() returned (finite
// values, like the observations); `out` is passed sized P x E and the environment fills every
// entry (it may resize it to its own row count). check_environment() tells at init time whether
// an environment fits the trainer.
// `actions` are the sampled actions clamped to [-1, 1] (rl_games clip_actions); the environment
// maps them to its physical range. `out.obs` is the observation after the step (the first of the
// next episode where one ended), `terminated` marks a terminal state, `truncated` a time limit.
//
// What one iteration does (docs/learning.md has the rl_games correspondence):
//   collect: for t < horizon: x = normalise(obs) (statistics frozen), mu = actor(x), v =
//     denormalise(critic(x)), a = mu + exp(log_std) N(0, 1), step the environments with
//     clamp(a, -1, 1); then GAE with the time-out bootstrap (gae.hpp).
//   update: value statistics updated with the values, then with the returns (both normalised
//     right after their own update, rl_games prepare_dataset); advantages normalised over the
//     whole batch; then mini_epochs passes over contiguous minibatches of the env-major batch
//     (rl_games does not shuffle): the observation statistics are updated with the minibatch
//     (rl_games normalises in training mode), forward, losses, backward, global gradient-norm
//     clipping, one Adam step over actor, log-std and critic together; the stored mu / sigma of
//     the minibatch become the current ones (rl_games update_mu_sigma) and the learning rate is
//     adapted with the minibatch KL.
// Asymmetric critic (privileged_size > 0, not the paper's): the critic's input is the actor's
// normalised observation with the P privileged rows below it, normalised by their own running
// statistics (updated like the observation's); the actor never sees them, so the exported policy
// is unchanged in form. Actor, log-std and critic still share one Adam step and one gradient-norm
// clip (rl_games' separate central-value network with its own optimiser is not replicated).
// Memory: init() sizes every buffer; collect() and update() reuse them (no buffer is resized;
// Eigen's GEMM may still take packing workspace for large products, docs/learning.md).
// Threads: the environments step themselves (e.g. ReachTask on sim::BatchStepper); the rollout's
// network passes run in PpoConfig::rollout_threads column blocks, in parallel when the
// application builds with OpenMP (the header needs no OpenMP: the pragma is compiled only under
// _OPENMP), one after the other otherwise.
// Deterministic: same seed, same build and thread count give bit-identical iterations.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "aeromanip/learning/adam.hpp"
#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/learning/gae.hpp"
#include "aeromanip/learning/gaussian_policy.hpp"
#include "aeromanip/learning/lr_schedule.hpp"
#include "aeromanip/learning/ppo_loss.hpp"
#include "aeromanip/learning/running_mean_std.hpp"
#include "aeromanip/sim/random.hpp"

namespace aeromanip {
namespace learning {

/// What an environment writes in step(): E columns / entries.
template <typename Scalar>
struct EnvStep {
  BatchMatrix<Scalar> obs;                                    ///< O x E
  BatchVector<Scalar> reward;                                 ///< E
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> terminated;  ///< E, 0/1
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> truncated;   ///< E, 0/1
};

/// Settings. Defaults: the paper's where it states them (network [512, 256, 128] ELU, horizon
/// 32, minibatch 8192, 4 epochs, gamma 0.99, lr 1e-4 adaptive with KL threshold 0.008, clip
/// 0.1), rl_games' otherwise (docs/learning.md lists each choice).
struct PpoConfig {
  /// Hidden layer widths of the actor (the paper's).
  std::vector<int> actor_hidden{512, 256, 128};
  /// Hidden layer widths of the critic.
  std::vector<int> critic_hidden{512, 256, 128};
  /// Hidden activation of both networks.
  Activation activation = Activation::kElu;
  /// Steps per environment collected each iteration, >= 1.
  int horizon = 32;
  /// Samples per minibatch, >= 2; must divide horizon * num_envs.
  int minibatch_size = 8192;
  /// Passes over the batch per iteration, >= 1.
  int mini_epochs = 4;
  /// Discount factor, in [0, 1].
  double gamma = 0.99;
  double tau = 0.95;  ///< GAE lambda
  /// Optimiser settings (the initial learning rate is adam.lr).
  AdamParams adam{};
  /// Learning-rate schedule.
  AdaptiveLrParams schedule{};
  /// Loss coefficients.
  PpoLossParams loss{};
  /// Clip the global gradient norm to grad_norm before each Adam step (rl_games truncate_grads).
  bool truncate_grads = true;
  /// Maximum global gradient norm, > 0.
  double grad_norm = 1.0;
  /// Normalise observations with running statistics (RunningMeanStd).
  bool normalize_input = true;
  /// Train the critic on normalised values and returns (running value statistics).
  bool normalize_value = true;
  /// Normalise the advantages over the whole batch.
  bool normalize_advantage = true;
  /// Bootstrap the value at time-limit truncation (gae.hpp).
  bool value_bootstrap = true;
  double sigma_init = 0.0;  ///< initial log-std (rl_games const_initializer 0: std 1)
  /// Upper bound of every log-std component (+inf: none, rl_games). The trainer projects the
  /// log-std onto it at init() and after every Adam step; set_log_std_max() changes it between
  /// iterations (an exploration schedule). Not NaN.
  double log_std_max = std::numeric_limits<double>::infinity();
  /// Seed of the initialisation, the action noise and the first environment reset.
  std::uint64_t seed = 1;
  /// Privileged inputs of an asymmetric critic: the environment's privileged_observation() rows
  /// (quantities the actor cannot observe, e.g. its domain-randomisation draw) are appended to
  /// the critic's input. >= 0; 0 (default): the critic sees the actor's observation, as rl_games
  /// and the paper.
  int privileged_size = 0;
  /// Threads for the rollout's network passes (normalisation, actor, critic), >= 1: the
  /// environments' columns are split into this many contiguous blocks, each evaluated on its own
  /// copy of the networks' activation buffers, in parallel with OpenMP (a BLAS called inside a
  /// parallel region runs single-threaded there) or in turn without it. With Eigen's own GEMM a
  /// column's result does not depend on the block it is in (tested); a BLAS (EIGEN_USE_BLAS) may
  /// pick other kernels for narrower products, so there a run is bit-reproducible for one
  /// rollout_threads value, and another value can change the last bits. 1 (default): one block,
  /// the update's own buffers.
  int rollout_threads = 1;

  /// horizon, minibatch_size, mini_epochs in range; gamma and tau in [0, 1]; the sub-settings
  /// valid; grad_norm > 0; finite sigma_init; log_std_max not NaN.
  bool valid() const noexcept {
    return horizon >= 1 && minibatch_size >= 2 && mini_epochs >= 1 && gamma >= 0.0 &&
           gamma <= 1.0 && tau >= 0.0 && tau <= 1.0 && adam.valid() && schedule.valid() &&
           loss.valid() && grad_norm > 0.0 && std::isfinite(sigma_init) &&
           !std::isnan(log_std_max) && privileged_size >= 0 && rollout_threads >= 1;
  }
};

/// Figures of one iteration.
struct PpoIterationStats {
  /// Iterations completed, this one included.
  long iteration = 0;
  long long samples = 0;   ///< environment steps so far
  int episodes = 0;        ///< episodes completed during the collection
  double mean_return = 0;  ///< undiscounted, over those episodes (NaN when none)
  double mean_length = 0;  ///< steps, over those episodes (NaN when none)
  double mean_reward = 0;  ///< per step, over the collection
  /** @var PpoIterationStats::critic_loss
      Value loss, mean over the last epoch's minibatches. */
  /** @var PpoIterationStats::entropy
      Policy entropy, mean over the last epoch's minibatches. */
  /// Actor (surrogate) loss, mean over the last epoch's minibatches.
  double actor_loss = 0, critic_loss = 0, entropy = 0, bounds_loss = 0;  ///< last epoch means
  double kl = 0;             ///< mean minibatch KL of the last epoch
  double clip_fraction = 0;  ///< last epoch mean
  double grad_norm = 0;      ///< mean pre-clipping norm over all minibatches
  double lr = 0;             ///< learning rate after the update
};

namespace detail {
template <class Env, class M, class = void>
struct has_privileged_observation : std::false_type {};
template <class Env, class M>
struct has_privileged_observation<
    Env, M,
    std::void_t<decltype(std::declval<const Env&>().privileged_observation(std::declval<M&>()))>>
    : std::true_type {};
}  // namespace detail

/// The PPO driver of this header's comment: Gaussian actor, critic and log-std in one parameter
/// array, rollout buffers, collection over a batched environment and the minibatch update.
/// Sized by init() (allocates); collect() and update() reuse the buffers. Scalar is the type of
/// the networks and buffers (statistics are kept in double).
template <typename Scalar>
class PpoTrainer {
 public:
  /// A batch, one sample per column.
  using Matrix = BatchMatrix<Scalar>;
  /// A column vector (parameters, per-sample values).
  using Vector = BatchVector<Scalar>;
  /// Row-major matrix: an (E x T) view of an env-major rollout buffer.
  using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  /// 0/1 flags per sample.
  using Flags = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>;

  /// Sizes every buffer (init time). False for an invalid config or when the minibatch size
  /// does not divide horizon * num_envs (rl_games requires the same).
  bool init(const PpoConfig& c, int observation_size, int action_size, int num_envs) {
    if (!c.valid() || observation_size < 1 || action_size < 1 || num_envs < 1) return false;
    const long long batch = static_cast<long long>(c.horizon) * num_envs;
    if (batch % c.minibatch_size != 0 || c.minibatch_size > batch) return false;
    cfg_ = c;
    O_ = observation_size;
    A_ = action_size;
    E_ = num_envs;
    T_ = c.horizon;
    N_ = int(batch);
    P_ = c.privileged_size;
    const int max_batch = std::max(E_, c.minibatch_size);
    std::vector<int> as{O_}, cs{O_ + P_};
    as.insert(as.end(), c.actor_hidden.begin(), c.actor_hidden.end());
    cs.insert(cs.end(), c.critic_hidden.begin(), c.critic_hidden.end());
    as.push_back(A_);
    cs.push_back(1);
    if (!actor_.init(as, c.activation, max_batch) || !critic_.init(cs, c.activation, max_batch)) {
      return false;
    }
    // Rollout blocks beyond the first run on networks of their own (block 0 uses actor_/critic_).
    roll_blocks_ = std::min(c.rollout_threads, E_);
    const int block_cols = (E_ + roll_blocks_ - 1) / roll_blocks_;
    roll_actor_.assign(std::size_t(roll_blocks_ - 1), BatchedMlp<Scalar>{});
    roll_critic_.assign(std::size_t(roll_blocks_ - 1), BatchedMlp<Scalar>{});
    for (std::size_t r = 0; r + 1 < std::size_t(roll_blocks_); ++r) {
      if (!roll_actor_[r].init(as, c.activation, block_cols) ||
          !roll_critic_[r].init(cs, c.activation, block_cols)) {
        return false;
      }
      roll_actor_[r].set_elu_kernel(actor_.elu_kernel());
      roll_critic_[r].set_elu_kernel(critic_.elu_kernel());
    }
    actor_offset_ = 0;
    log_std_offset_ = actor_.parameter_count();
    critic_offset_ = log_std_offset_ + std::size_t(A_);
    params_.setZero(Eigen::Index(critic_offset_ + critic_.parameter_count()));
    grads_.setZero(params_.size());
    sim::Rng init_rng(c.seed ^ 0x9b1d0a3c5e7f2468ULL);
    actor_.initialize(params_.data() + actor_offset_, init_rng);
    critic_.initialize(params_.data() + critic_offset_, init_rng);
    log_std().setConstant(static_cast<Scalar>(c.sigma_init));
    log_std_max_ = c.log_std_max;
    project_log_std();
    if (!adam_.init(std::size_t(params_.size()), c.adam)) return false;
    lr_ = c.adam.lr;
    obs_rms_.init(O_);
    value_rms_.init(1);
    if (P_ > 0) {
      priv_rms_.init(P_);
    } else {
      priv_rms_ = RunningMeanStd{};
    }
    priv_.setZero(P_, E_);
    b_priv_.setZero(P_, N_);
    xc_env_.setZero(P_ > 0 ? O_ + P_ : 0, E_);
    xc_mb_.setZero(P_ > 0 ? O_ + P_ : 0, c.minibatch_size);
    rng_.seed_with(c.seed);
    step_.obs.setZero(O_, E_);
    step_.reward.setZero(E_);
    step_.terminated.setZero(E_);
    step_.truncated.setZero(E_);
    obs_.setZero(O_, E_);
    x_env_.setZero(O_, E_);
    act_env_.setZero(A_, E_);
    mu_env_.setZero(A_, E_);
    clipped_env_.setZero(A_, E_);
    nl_env_.setZero(E_);
    v_env_.setZero(1, E_);
    b_obs_.setZero(O_, N_);
    b_act_.setZero(A_, N_);
    b_mu_.setZero(A_, N_);
    b_sigma_.setZero(A_, N_);
    b_nlp_.setZero(N_);
    b_val_.setZero(N_);
    b_rew_.setZero(N_);
    b_done_.setZero(N_);
    b_trunc_.setZero(N_);
    b_adv_.setZero(N_);
    b_ret_.setZero(N_);
    b_val_n_.setZero(N_);
    b_ret_n_.setZero(N_);
    last_v_.setZero(E_);
    x_mb_.setZero(O_, c.minibatch_size);
    d_mu_.setZero(A_, c.minibatch_size);
    d_v_.setZero(1, c.minibatch_size);
    d_ls_.setZero(A_);
    ep_return_.setZero(E_);
    ep_length_.setZero(E_);
    iteration_ = 0;
    samples_ = 0;
    have_obs_ = false;
    return true;
  }

  /// The settings given to init().
  const PpoConfig& config() const noexcept { return cfg_; }
  /// Observation size O.
  int observation_size() const noexcept { return O_; }
  /// Privileged rows P of the critic's input (0: the critic sees the observation alone).
  int privileged_size() const noexcept { return P_; }
  /// Action size A.
  int action_size() const noexcept { return A_; }
  /// Number of environments E.
  int num_envs() const noexcept { return E_; }
  /// Samples per iteration, horizon * num_envs.
  int batch_size() const noexcept { return N_; }

  /// Selects the ELU kernel of every network, the rollout blocks' included (benchmarks compare
  /// them); false, and no change, where `k` is not available in this build on this CPU.
  bool set_elu_kernel(EluKernel k) noexcept {
    if (!elu_kernel_available<Scalar>(k)) return false;
    actor_.set_elu_kernel(k);
    critic_.set_elu_kernel(k);
    for (auto& n : roll_actor_) n.set_elu_kernel(k);
    for (auto& n : roll_critic_) n.set_elu_kernel(k);
    return true;
  }

  /// The actor network (its parameters are actor_parameters()).
  BatchedMlp<Scalar>& actor() noexcept { return actor_; }
  /// The critic network (its parameters are critic_parameters()).
  BatchedMlp<Scalar>& critic() noexcept { return critic_; }
  /// The actor network.
  const BatchedMlp<Scalar>& actor() const noexcept { return actor_; }
  /// The critic network.
  const BatchedMlp<Scalar>& critic() const noexcept { return critic_; }
  /// All trainable parameters: [actor | log_std (A) | critic], each network in its own layout.
  Vector& parameters() noexcept { return params_; }
  /// All trainable parameters (read-only).
  const Vector& parameters() const noexcept { return params_; }
  /// Gradient of the last minibatch (after norm clipping when truncate_grads), in the layout
  /// of parameters().
  const Vector& gradients() const noexcept { return grads_; }
  /// The actor's part of parameters(), in BatchedMlp layout.
  Scalar* actor_parameters() noexcept { return params_.data() + actor_offset_; }
  /// The actor's part of parameters() (read-only).
  const Scalar* actor_parameters() const noexcept { return params_.data() + actor_offset_; }
  /// The critic's part of parameters(), in BatchedMlp layout.
  Scalar* critic_parameters() noexcept { return params_.data() + critic_offset_; }
  /// The critic's part of parameters() (read-only).
  const Scalar* critic_parameters() const noexcept { return params_.data() + critic_offset_; }
  /// The state-independent log standard deviations of the policy (A entries inside parameters()).
  Eigen::Map<Vector> log_std() noexcept {
    return Eigen::Map<Vector>(params_.data() + log_std_offset_, A_);
  }
  /// The policy's log standard deviations (read-only).
  Eigen::Map<const Vector> log_std() const noexcept {
    return Eigen::Map<const Vector>(params_.data() + log_std_offset_, A_);
  }
  /// Running observation statistics (used when normalize_input).
  RunningMeanStd& observation_statistics() noexcept { return obs_rms_; }
  /// Running observation statistics (read-only).
  const RunningMeanStd& observation_statistics() const noexcept { return obs_rms_; }
  /// Running value statistics (used when normalize_value).
  RunningMeanStd& value_statistics() noexcept { return value_rms_; }
  /// Running value statistics (read-only).
  const RunningMeanStd& value_statistics() const noexcept { return value_rms_; }
  /// Running statistics of the critic's privileged inputs (size P; empty when P = 0).
  RunningMeanStd& privileged_statistics() noexcept { return priv_rms_; }
  /// Running statistics of the privileged inputs (read-only).
  const RunningMeanStd& privileged_statistics() const noexcept { return priv_rms_; }
  /// The optimiser (for checkpoints).
  Adam<Scalar>& optimizer() noexcept { return adam_; }
  /// Current learning rate (after the schedule).
  double learning_rate() const noexcept { return lr_; }
  /// Iterations completed.
  long iteration() const noexcept { return iteration_; }
  /// Environment steps collected so far.
  long long samples() const noexcept { return samples_; }
  /// For resuming from a checkpoint (with parameters(), optimizer().set_state() and the
  /// statistics' set_state()): iteration and sample counters and the current learning rate.
  void set_progress(long iteration, long long samples, double lr) noexcept {
    iteration_ = iteration;
    samples_ = samples;
    lr_ = lr;
    adam_.set_lr(lr);
  }

  /// Upper bound of the log-std from now on (between iterations; see PpoConfig::log_std_max):
  /// the current log-std is projected onto it at once and after every later Adam step. The
  /// Adam moments are kept (a projected gradient step). NaN is ignored. Not saved in
  /// checkpoints: the caller's schedule sets it again after a resume.
  void set_log_std_max(double m) noexcept {
    if (std::isnan(m)) return;
    log_std_max_ = m;
    project_log_std();
  }
  /// The current upper bound of the log-std (+inf: none).
  double log_std_max() const noexcept { return log_std_max_; }

  /// Upper bound of the learning rate from now on (between iterations; the schedule's max_lr,
  /// a decaying cap for a learning-rate schedule): a current rate above it is lowered to it at
  /// once, and the adaptive schedule never raises it past it. A value that is not finite or is
  /// below the schedule's min_lr is ignored. Not saved in checkpoints: the caller's schedule
  /// sets it again after a resume.
  void set_max_learning_rate(double m) noexcept {
    if (!std::isfinite(m) || !(m >= cfg_.schedule.min_lr)) return;
    cfg_.schedule.max_lr = m;
    if (lr_ > m) {
      lr_ = m;
      adam_.set_lr(m);
    }
  }
  /// The current upper bound of the learning rate.
  double max_learning_rate() const noexcept { return cfg_.schedule.max_lr; }

  /// Freezes (true) or resumes (false) the running statistics of the inputs (observation and
  /// privileged rows) from the next update on (between iterations): frozen, update() normalises
  /// with them but no longer merges the minibatches into them. Not rl_games' (its statistics
  /// follow the data throughout); not saved in checkpoints.
  void set_input_statistics_frozen(bool frozen) noexcept { inputs_frozen_ = frozen; }
  /// True while the input statistics are frozen.
  bool input_statistics_frozen() const noexcept { return inputs_frozen_; }

  /// Deterministic action mu (before any clamp) for raw observations (O x n, any n >= 0), with
  /// the current statistics (not updated): what the exported evaluator computes. A batch wider
  /// than the trainer's buffers (the minibatch) is evaluated in slices of that width, column by
  /// column the same numbers; mu is resized to A x n (allocates when its size changes).
  template <typename Derived>
  void deterministic_action(const Eigen::MatrixBase<Derived>& obs, Matrix& mu) {
    const Eigen::Index n = obs.cols();
    const Eigen::Index cap = std::min<Eigen::Index>(x_mb_.cols(), Eigen::Index(actor_.max_batch()));
    AEROMANIP_ASSERT(cap > 0 && obs.rows() == x_mb_.rows());
    mu.resize(A_, n);
    for (Eigen::Index k0 = 0; k0 < n; k0 += cap) {
      const Eigen::Index m = std::min(cap, n - k0);
      auto x = x_mb_.leftCols(m);
      normalize_obs(obs.middleCols(k0, m), x);
      mu.middleCols(k0, m) = actor_.forward(actor_parameters(), x);
    }
  }

  /// nullptr when `env` fits the initialised trainer (init time): its observation, action and
  /// environment counts, and for an asymmetric critic a privileged_observation() that fills P x
  /// E entries with finite values; otherwise what does not fit. A trainer fed an environment that
  /// does not fit is undefined (an asymmetric critic then sees zeros in place of privileged rows of
  /// the wrong size).
  template <class Env>
  const char* check_environment(const Env& env) const {
    if (env.observation_size() != O_ || env.action_size() != A_ || env.num_envs() != E_)
      return "the environment's observation, action or environment count differs from the "
             "trainer's";
    if constexpr (detail::has_privileged_observation<Env, Matrix>::value) {
      if (P_ > 0) {
        Matrix p = Matrix::Constant(P_, E_, std::numeric_limits<Scalar>::quiet_NaN());
        env.privileged_observation(p);
        if (p.rows() != P_ || p.cols() != E_ || !p.allFinite())
          return "the environment's privileged_observation() does not fill "
                 "PpoConfig::privileged_size finite rows per environment";
      }
    } else if (P_ > 0) {
      return "the environment has no privileged_observation() for the asymmetric critic";
    }
    return nullptr;
  }

  /// Reset the environments with `seed` (call once before the first iteration).
  template <class Env>
  void reset(Env& env, std::uint64_t seed) {
    env.reset(seed, obs_);
    fetch_privileged(env);
    ep_return_.setZero();
    ep_length_.setZero();
    have_obs_ = true;
  }

  /// One iteration: collect horizon * num_envs samples, then update.
  template <class Env>
  PpoIterationStats iterate(Env& env) {
    PpoIterationStats s;
    collect(env, s);
    update(s);
    s.iteration = ++iteration_;
    s.samples = samples_;
    s.lr = lr_;
    return s;
  }

  /// The collection half of iterate(): horizon steps of every environment with sampled actions
  /// (statistics frozen), then GAE. Fills the episode and reward figures of s. Resets the
  /// environments with config().seed first if reset() was never called.
  template <class Env>
  void collect(Env& env, PpoIterationStats& s) {
    if (!have_obs_) reset(env, cfg_.seed);
    double ret_sum = 0.0, len_sum = 0.0, rew_sum = 0.0;
    int episodes = 0;
    for (int t = 0; t < T_; ++t) {
      run_rollout_blocks([this](int r) { rollout_block(r); });
      gaussian_sample<Scalar>(mu_env_, log_std(), rng_, act_env_);  // one stream: in order
      run_rollout_blocks([this, t](int r) { store_block(r, t); });
      env.step(clipped_env_, step_);
      obs_ = step_.obs;
      fetch_privileged(env);
      for (int e = 0; e < E_; ++e) {
        const Eigen::Index k = Eigen::Index(e) * T_ + t;
        const bool trunc = step_.truncated(e) != 0;
        const bool done = trunc || step_.terminated(e) != 0;
        b_rew_(k) = step_.reward(e);
        b_done_(k) = done ? 1 : 0;
        b_trunc_(k) = trunc ? 1 : 0;
        rew_sum += double(step_.reward(e));
        ep_return_(e) += double(step_.reward(e));
        ep_length_(e) += 1.0;
        if (done) {
          ret_sum += ep_return_(e);
          len_sum += ep_length_(e);
          ++episodes;
          ep_return_(e) = 0.0;
          ep_length_(e) = 0.0;
        }
      }
    }
    samples_ += N_;
    normalize_obs(obs_, x_env_);
    value_to_env_scale(critic_.forward(critic_parameters(), critic_input(x_env_, priv_, xc_env_)),
                       v_env_);
    last_v_ = v_env_.row(0).transpose();
    Eigen::Map<RowMatrix> rew(b_rew_.data(), E_, T_), val(b_val_.data(), E_, T_);
    Eigen::Map<RowMatrix> adv(b_adv_.data(), E_, T_), ret(b_ret_.data(), E_, T_);
    Eigen::Map<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
        done(b_done_.data(), E_, T_), trunc(b_trunc_.data(), E_, T_);
    bootstrap_and_gae(static_cast<Scalar>(cfg_.gamma), static_cast<Scalar>(cfg_.tau), rew, val,
                      done, trunc, last_v_, adv, ret, cfg_.value_bootstrap);
    s.episodes = episodes;
    s.mean_return = episodes > 0 ? ret_sum / episodes : std::nan("");
    s.mean_length = episodes > 0 ? len_sum / episodes : std::nan("");
    s.mean_reward = rew_sum / double(N_);
  }

  /// The PPO update over the collected batch (see the header comment).
  void update(PpoIterationStats& s) {
    // rl_games prepare_dataset: advantages are returns - values before any normalisation.
    if (cfg_.normalize_value) {
      const Eigen::Map<const Matrix> val(b_val_.data(), 1, N_), ret(b_ret_.data(), 1, N_);
      Eigen::Map<Matrix> val_n(b_val_n_.data(), 1, N_), ret_n(b_ret_n_.data(), 1, N_);
      value_rms_.update(val);
      value_rms_.normalize(val, val_n);
      value_rms_.update(ret);
      value_rms_.normalize(ret, ret_n);
    } else {
      b_val_n_ = b_val_;
      b_ret_n_ = b_ret_;
    }
    if (cfg_.normalize_advantage) normalize_advantages(b_adv_);
    const int M = cfg_.minibatch_size;
    const int n_mb = N_ / M;
    double gn_sum = 0.0;
    for (int ep = 0; ep < cfg_.mini_epochs; ++ep) {
      PpoLosses sum;
      for (int mb = 0; mb < n_mb; ++mb) {
        const Eigen::Index k0 = Eigen::Index(mb) * M;
        const auto obs = b_obs_.middleCols(k0, M);
        if (cfg_.normalize_input && !inputs_frozen_) {
          obs_rms_.update(obs);
          if (P_ > 0) priv_rms_.update(b_priv_.middleCols(k0, M));
        }
        normalize_obs(obs, x_mb_);
        const PpoLosses l = minibatch_step(k0, M, gn_sum);
        sum.actor += l.actor;
        sum.critic += l.critic;
        sum.entropy += l.entropy;
        sum.bounds += l.bounds;
        sum.kl += l.kl;
        sum.clip_fraction += l.clip_fraction;
        lr_ = adaptive_lr_update(cfg_.schedule, lr_, l.kl);
        adam_.set_lr(lr_);
      }
      s.actor_loss = sum.actor / n_mb;
      s.critic_loss = sum.critic / n_mb;
      s.entropy = sum.entropy / n_mb;
      s.bounds_loss = sum.bounds / n_mb;
      s.kl = sum.kl / n_mb;
      s.clip_fraction = sum.clip_fraction / n_mb;
    }
    s.grad_norm = gn_sum / double(n_mb * cfg_.mini_epochs);
  }

  /// Rollout buffers (env-major: column e * horizon + t), for inspection and tests.
  const Matrix& batch_observations() const noexcept { return b_obs_; }
  /// Advantages of the last collection (normalised in place by update() when
  /// normalize_advantage).
  const Vector& batch_advantages() const noexcept { return b_adv_; }
  /// Returns R = A + V of the last collection (environment reward scale).
  const Vector& batch_returns() const noexcept { return b_ret_; }
  /// Critic values of the collected states (environment reward scale).
  const Vector& batch_values() const noexcept { return b_val_; }
  /// Privileged inputs of the collected states (P x batch, env-major like the observations).
  const Matrix& batch_privileged() const noexcept { return b_priv_; }

 private:
  template <typename DX, typename DO>
  void normalize_obs(const Eigen::MatrixBase<DX>& obs, DO&& out) const {
    if (cfg_.normalize_input) {
      obs_rms_.normalize(obs, out);
    } else {
      out = obs;
    }
  }

  // The critic's input for normalised observations x (O x n) and the privileged rows of the
  // same samples (P x n): x itself without privileged inputs, otherwise xc = [x; normalised
  // priv] (xc sized for at least n columns; its first n are written and used).
  template <typename DP>
  const Matrix& critic_input(const Matrix& x, const Eigen::MatrixBase<DP>& priv, Matrix& xc) const {
    if (P_ == 0) return x;
    AEROMANIP_ASSERT(xc.cols() == x.cols() && priv.cols() == x.cols());
    xc.topRows(O_) = x;
    privileged_rows(priv, xc.bottomRows(P_));
    return xc;
  }

  // The privileged rows of the critic's input: priv normalised by its own statistics (or as is).
  template <typename DP, typename DR>
  void privileged_rows(const Eigen::MatrixBase<DP>& priv, DR&& rows) const {
    if (cfg_.normalize_input) {
      priv_rms_.normalize(priv, rows);
    } else {
      rows = priv;
    }
  }

  template <class Env>
  void fetch_privileged(Env& env) {
    if constexpr (detail::has_privileged_observation<Env, Matrix>::value) {
      if (P_ > 0) {
        env.privileged_observation(priv_);
        // An environment that check_environment() would refuse: keep the buffers' shape.
        if (priv_.rows() != P_ || priv_.cols() != E_) priv_.setZero(P_, E_);
      }
    } else {
      // An environment without privileged_observation() cannot feed an asymmetric critic.
      AEROMANIP_ASSERT(P_ == 0);
    }
  }

  // f(r) for every rollout block r, in parallel (see PpoConfig::rollout_threads).
  template <typename F>
  void run_rollout_blocks(F&& f) noexcept {
    const int R = roll_blocks_;
#if defined(_OPENMP)
#pragma omp parallel for num_threads(R) schedule(static) if (R > 1)
#endif
    for (int r = 0; r < R; ++r) f(r);
  }

  // The environment columns [begin, begin + count) of rollout block r.
  void block_columns(int r, Eigen::Index& begin, Eigen::Index& count) const noexcept {
    begin = Eigen::Index(E_) * r / roll_blocks_;
    count = Eigen::Index(E_) * (r + 1) / roll_blocks_ - begin;
  }

  // After sampling, for block r at step t: the actions' neglogp, the samples into the rollout
  // buffers (env-major, as rl_games flattens), the clamped actions for the environments.
  void store_block(int r, int t) noexcept {
    Eigen::Index b = 0, n = 0;
    block_columns(r, b, n);
    if (n == 0) return;
    auto nl = nl_env_.segment(b, n);
    gaussian_neglogp<Scalar>(act_env_.middleCols(b, n), mu_env_.middleCols(b, n), log_std(), nl);
    for (Eigen::Index e = b; e < b + n; ++e) {
      const Eigen::Index k = e * T_ + t;
      b_obs_.col(k) = obs_.col(e);
      if (P_ > 0) b_priv_.col(k) = priv_.col(e);
      b_act_.col(k) = act_env_.col(e);
      b_mu_.col(k) = mu_env_.col(e);
      for (int a = 0; a < A_; ++a) {
        using std::exp;
        b_sigma_(a, k) = exp(log_std()(a));
      }
      b_nlp_(k) = nl_env_(e);
      b_val_(k) = v_env_(0, e);
    }
    clipped_env_.middleCols(b, n) =
        act_env_.middleCols(b, n).cwiseMax(Scalar(-1)).cwiseMin(Scalar(1));
  }

  // The rollout's network passes for block r: normalised observations into x_env_, the actor's
  // mean into mu_env_, values (environment scale) into v_env_.
  void rollout_block(int r) noexcept {
    Eigen::Index b = 0, n = 0;
    block_columns(r, b, n);
    if (n == 0) return;
    BatchedMlp<Scalar>& actor = r == 0 ? actor_ : roll_actor_[std::size_t(r) - 1];
    BatchedMlp<Scalar>& critic = r == 0 ? critic_ : roll_critic_[std::size_t(r) - 1];
    auto x = x_env_.middleCols(b, n);
    normalize_obs(obs_.middleCols(b, n), x);
    mu_env_.middleCols(b, n) = actor.forward(actor_parameters(), x);
    auto v = v_env_.middleCols(b, n);
    if (P_ == 0) {
      value_to_env_scale(critic.forward(critic_parameters(), x), v);
      return;
    }
    auto xc = xc_env_.middleCols(b, n);
    xc.topRows(O_) = x;
    privileged_rows(priv_.middleCols(b, n), xc.bottomRows(P_));
    value_to_env_scale(critic.forward(critic_parameters(), xc), v);
  }

  template <typename DV, typename DO>
  void value_to_env_scale(const DV& v, DO&& out) const {
    if (cfg_.normalize_value) {
      value_rms_.denormalize(v, out);
    } else {
      out = v;
    }
  }

  // Forward, losses, backward, clipping, Adam on the minibatch at k0 (x_mb_ holds its
  // normalised observations); stores the current mu / sigma as the minibatch's old ones.
  PpoLosses minibatch_step(Eigen::Index k0, int M, double& gn_sum) {
    const auto mu = actor_.forward(actor_parameters(), x_mb_);
    const Matrix& xc = critic_input(x_mb_, b_priv_.middleCols(k0, M), xc_mb_);
    const auto v = critic_.forward(critic_parameters(), xc);
    const PpoLosses l = ppo_loss<Scalar>(
        cfg_.loss, mu, log_std(), v, b_act_.middleCols(k0, M), b_nlp_.segment(k0, M),
        b_val_n_.segment(k0, M), b_adv_.segment(k0, M), b_ret_n_.segment(k0, M),
        b_mu_.middleCols(k0, M), b_sigma_.middleCols(k0, M), d_mu_, d_ls_, d_v_);
    actor_.backward(actor_parameters(), x_mb_, d_mu_, grads_.data() + actor_offset_);
    critic_.backward(critic_parameters(), xc, d_v_, grads_.data() + critic_offset_);
    grads_.segment(Eigen::Index(log_std_offset_), A_) = d_ls_;
    if (cfg_.truncate_grads) {
      gn_sum += clip_gradient_norm(grads_.data(), std::size_t(grads_.size()), cfg_.grad_norm);
    } else {
      gn_sum += gradient_norm(grads_.data(), std::size_t(grads_.size()));
    }
    b_mu_.middleCols(k0, M) = mu;
    for (int a = 0; a < A_; ++a) {
      using std::exp;
      b_sigma_.block(a, k0, 1, M).setConstant(exp(log_std()(a)));
    }
    adam_.step(params_.data(), grads_.data());
    project_log_std();
    return l;
  }

  void project_log_std() noexcept {
    if (!(log_std_max_ < std::numeric_limits<double>::infinity())) return;
    const Scalar m = static_cast<Scalar>(log_std_max_);
    for (int a = 0; a < A_; ++a) log_std()(a) = std::min(log_std()(a), m);
  }

  PpoConfig cfg_;
  int O_ = 0, A_ = 0, E_ = 0, T_ = 0, N_ = 0, P_ = 0;
  BatchedMlp<Scalar> actor_, critic_;
  std::size_t actor_offset_ = 0, log_std_offset_ = 0, critic_offset_ = 0;
  double log_std_max_ = std::numeric_limits<double>::infinity();
  Vector params_, grads_;
  Adam<Scalar> adam_;
  double lr_ = 0;
  RunningMeanStd obs_rms_, value_rms_, priv_rms_;
  sim::Rng rng_;
  EnvStep<Scalar> step_;
  Matrix obs_, x_env_, act_env_, mu_env_, clipped_env_, v_env_;
  int roll_blocks_ = 1;                                       // rollout column blocks
  std::vector<BatchedMlp<Scalar>> roll_actor_, roll_critic_;  // networks of blocks 1..R-1
  Vector nl_env_, last_v_;
  Matrix b_obs_, b_act_, b_mu_, b_sigma_;
  Vector b_nlp_, b_val_, b_rew_, b_adv_, b_ret_, b_val_n_, b_ret_n_;
  Flags b_done_, b_trunc_;
  Matrix x_mb_, d_mu_, d_v_;
  Matrix priv_, b_priv_, xc_env_, xc_mb_;  // privileged inputs (P rows; empty when P = 0)
  Vector d_ls_;
  Eigen::VectorXd ep_return_, ep_length_;
  long iteration_ = 0;
  long long samples_ = 0;
  bool have_obs_ = false;
  bool inputs_frozen_ = false;
};

}  // namespace learning
}  // namespace aeromanip
