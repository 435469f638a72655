#pragma once
// Checkpoints of a PpoTrainer: everything its update depends on, so training resumes where it
// stopped. TOOL TIME ONLY (file I/O, allocation).
//
// Stored: the sizes (observation, action, parameter count, scalar size) to refuse a checkpoint
// of another configuration; the iteration and sample counters and the current learning rate;
// every trainable parameter [actor | log_std | critic]; Adam's moments and step counter; the
// observation and value statistics (mean, var, count); with an asymmetric critic the size and
// statistics of its privileged inputs. Not stored: the sampling generator and
// the environments' states; a resumed run restarts its environments (reset with a new seed) and
// draws new exploration noise, so it is a continuation, not a bit-identical replay.
//
// Format (little-endian, as the machine writes it): "AEROCKPT", u32 version 1, u32 scalar bytes,
// i32 O, i32 A, u64 parameter count, i64 iteration, i64 samples, f64 lr, i64 adam step,
// then Scalar[P] parameters, Scalar[P] m, Scalar[P] v, and per statistics (observation: O,
// value: 1) f64 count, f64[n] mean, f64[n] var. Version 2 (written only for an asymmetric critic,
// PpoConfig::privileged_size = K > 0) has i32 K right after A and the privileged statistics
// (n = K) after the value's; a trainer without privileged inputs writes version 1.

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "aeromanip/learning/adam.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/learning/running_mean_std.hpp"

namespace aeromanip {
namespace learning {

namespace detail {
struct CheckpointFile {
  std::FILE* f = nullptr;
  explicit CheckpointFile(const std::string& path, const char* mode)
      : f(std::fopen(path.c_str(), mode)) {}
  ~CheckpointFile() {
    if (f) std::fclose(f);
  }
  CheckpointFile(const CheckpointFile&) = delete;
  CheckpointFile& operator=(const CheckpointFile&) = delete;
  template <typename T>
  bool put(const T* p, std::size_t n) {
    return std::fwrite(p, sizeof(T), n, f) == n;
  }
  template <typename T>
  bool get(T* p, std::size_t n) {
    return std::fread(p, sizeof(T), n, f) == n;
  }
};

inline bool put_stats(CheckpointFile& c, const RunningMeanStd& s) {
  const double count = s.count();
  return c.put(&count, 1) && c.put(s.mean().data(), std::size_t(s.size())) &&
         c.put(s.var().data(), std::size_t(s.size()));
}

inline bool get_stats(CheckpointFile& c, RunningMeanStd& s) {
  double count = 0;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(s.size()), var = Eigen::VectorXd::Zero(s.size());
  if (!c.get(&count, 1) || !c.get(mean.data(), std::size_t(s.size())) ||
      !c.get(var.data(), std::size_t(s.size())))
    return false;
  if (!mean.allFinite() || !var.allFinite() || !(var.array() >= 0.0).all() || !(count > 0.0))
    return false;
  s.set_state(mean, var, count);
  return true;
}
constexpr char kCheckpointMagic[8] = {'A', 'E', 'R', 'O', 'C', 'K', 'P', 'T'};
}  // namespace detail

/// Writes the trainer's state to `path`; false when the file cannot be written. Nothing of the
/// trainer changes (it is taken by non-const reference because PpoTrainer exposes its optimizer
/// only so).
template <typename Scalar>
bool save_checkpoint(const std::string& path, PpoTrainer<Scalar>& t) {
  detail::CheckpointFile c(path, "wb");
  if (!c.f) return false;
  const std::int32_t K = t.privileged_size();
  const std::uint32_t version = K > 0 ? 2 : 1, scalar_bytes = sizeof(Scalar);
  const std::int32_t O = t.observation_size(), A = t.action_size();
  const std::uint64_t P = std::uint64_t(t.parameters().size());
  const std::int64_t it = t.iteration(), samples = t.samples(), step = t.optimizer().step_count();
  const double lr = t.learning_rate();
  const Adam<Scalar>& opt = t.optimizer();
  return c.put(detail::kCheckpointMagic, 8) && c.put(&version, 1) && c.put(&scalar_bytes, 1) &&
         c.put(&O, 1) && c.put(&A, 1) && (K == 0 || c.put(&K, 1)) && c.put(&P, 1) &&
         c.put(&it, 1) && c.put(&samples, 1) && c.put(&lr, 1) && c.put(&step, 1) &&
         c.put(t.parameters().data(), std::size_t(P)) &&
         c.put(opt.first_moment().data(), std::size_t(P)) &&
         c.put(opt.second_moment().data(), std::size_t(P)) &&
         detail::put_stats(c, t.observation_statistics()) &&
         detail::put_stats(c, t.value_statistics()) &&
         (K == 0 || detail::put_stats(c, t.privileged_statistics())) && std::fflush(c.f) == 0;
}

/// Restores a checkpoint into an initialised trainer of the same configuration. nullptr on
/// success, otherwise why it was refused (the trainer is then unchanged only when the refusal
/// came before the parameters: reinitialise it after a failure).
template <typename Scalar>
const char* load_checkpoint(const std::string& path, PpoTrainer<Scalar>& t) {
  detail::CheckpointFile c(path, "rb");
  if (!c.f) return "cannot open the checkpoint";
  char magic[8];
  std::uint32_t version = 0, scalar_bytes = 0;
  std::int32_t O = 0, A = 0, K = 0;
  std::uint64_t P = 0;
  std::int64_t it = 0, samples = 0, step = 0;
  double lr = 0;
  if (!c.get(magic, 8) || std::memcmp(magic, detail::kCheckpointMagic, 8) != 0)
    return "not a checkpoint (magic)";
  if (!c.get(&version, 1) || (version != 1 && version != 2))
    return "unsupported checkpoint version";
  if (!c.get(&scalar_bytes, 1) || scalar_bytes != sizeof(Scalar))
    return "checkpoint scalar type differs";
  if (!c.get(&O, 1) || !c.get(&A, 1) || (version == 2 && !c.get(&K, 1)))
    return "checkpoint truncated";
  if (K != t.privileged_size())
    return K > 0 ? "checkpoint has an asymmetric critic (privileged inputs), the trainer not or "
                   "with another size"
                 : "checkpoint has no privileged critic inputs, the trainer has";
  if (!c.get(&P, 1) || O != t.observation_size() || A != t.action_size() ||
      P != std::uint64_t(t.parameters().size()))
    return "checkpoint sizes differ from the trainer's configuration";
  if (!c.get(&it, 1) || !c.get(&samples, 1) || !c.get(&lr, 1) || !c.get(&step, 1) || it < 0 ||
      samples < 0 || step < 0 || !(lr > 0.0))
    return "checkpoint counters invalid";
  using Vector = typename PpoTrainer<Scalar>::Vector;
  Vector params = Vector::Zero(Eigen::Index(P)), m = Vector::Zero(Eigen::Index(P)),
         v = Vector::Zero(Eigen::Index(P));
  if (!c.get(params.data(), std::size_t(P)) || !c.get(m.data(), std::size_t(P)) ||
      !c.get(v.data(), std::size_t(P)))
    return "checkpoint truncated";
  if (!params.allFinite() || !m.allFinite() || !v.allFinite()) return "checkpoint not finite";
  RunningMeanStd obs = t.observation_statistics(), val = t.value_statistics(),
                 priv = t.privileged_statistics();
  if (!detail::get_stats(c, obs) || !detail::get_stats(c, val) ||
      (K > 0 && !detail::get_stats(c, priv)))
    return "checkpoint statistics truncated or invalid";
  t.parameters() = params;
  t.optimizer().set_state(m, v, long(step));
  t.observation_statistics() = obs;
  t.value_statistics() = val;
  if (K > 0) t.privileged_statistics() = priv;
  t.set_progress(long(it), static_cast<long long>(samples), lr);
  return nullptr;
}

}  // namespace learning
}  // namespace aeromanip
