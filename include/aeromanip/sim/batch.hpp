#pragma once
// Batch stepping for the trainer: many independent environments (sim::Plant) advanced by one
// control period on a persistent pool of threads (the caller's thread takes part). Work is
// handed out in contiguous blocks of ~count / (8 threads) environments from an atomic counter,
// so a thread that shares its core with another process (a laptop, a CI runner) does not hold
// the others back, and each block is a run of neighbouring cache lines. Environments do not
// interact, so the result is bit-identical to a serial loop whatever the thread count (tested).
//
// The pool is created once (init time: std::thread); parallel_for() does not allocate: the work
// is passed as a function pointer + context, no std::function. Users link Threads::Threads
// (-pthread). Not for firmware.

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

#include "aeromanip/sim/plant.hpp"

namespace aeromanip {
namespace sim {

/// A persistent pool of threads that runs parallel_for() blocks (see the header comment).
class BatchStepper {
 public:
  static constexpr int kMaxThreads = 64;  ///< most threads a stepper runs

  /// threads >= 1 (clamped to [1, kMaxThreads]); threads - 1 workers are started.
  explicit BatchStepper(int threads) {
    threads_ = threads < 1 ? 1 : (threads > kMaxThreads ? kMaxThreads : threads);
    for (int i = 1; i < threads_; ++i)
      workers_[static_cast<std::size_t>(i)] = std::thread([this, i] { worker(i); });
  }
  ~BatchStepper() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      ++generation_;
    }
    cv_start_.notify_all();
    for (int i = 1; i < threads_; ++i) workers_[static_cast<std::size_t>(i)].join();
  }
  BatchStepper(const BatchStepper&) = delete;
  BatchStepper& operator=(const BatchStepper&) = delete;

  /// Number of threads, the caller included.
  int threads() const noexcept { return threads_; }

  /// Calls fn(ctx, begin, end) on contiguous blocks covering [0, count) exactly once, on all
  /// threads, and returns when all are done.
  void parallel_for(int count, void (*fn)(void*, int, int), void* ctx) {
    if (threads_ == 1 || count < 2) {
      fn(ctx, 0, count);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = fn;
      ctx_ = ctx;
      count_ = count;
      block_ = count / (8 * threads_) > 0 ? count / (8 * threads_) : 1;
      next_.store(0, std::memory_order_relaxed);
      pending_ = threads_ - 1;
      ++generation_;
    }
    cv_start_.notify_all();
    run_chunk(0);
    std::unique_lock<std::mutex> lock(mutex_);
    cv_done_.wait(lock, [this] { return pending_ == 0; });
  }

  /// Lambda convenience: f(begin, end).
  template <typename F>
  void parallel_for(int count, F& f) {
    parallel_for(
        count, [](void* c, int b, int e) { (*static_cast<F*>(c))(b, e); }, &f);
  }

 private:
  void run_chunk(int /*thread*/) {
    for (;;) {
      const int b = next_.fetch_add(block_, std::memory_order_relaxed);
      if (b >= count_) return;
      const int e = b + block_ < count_ ? b + block_ : count_;
      fn_(ctx_, b, e);
    }
  }
  void worker(int t) {
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_start_.wait(lock, [&] { return generation_ != seen; });
        seen = generation_;
        if (stop_) return;
      }
      run_chunk(t);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--pending_ == 0) cv_done_.notify_one();
      }
    }
  }

  int threads_ = 1;
  std::array<std::thread, static_cast<std::size_t>(kMaxThreads)> workers_;
  std::mutex mutex_;
  std::condition_variable cv_start_, cv_done_;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  void (*fn_)(void*, int, int) = nullptr;
  void* ctx_ = nullptr;
  int count_ = 0;
  int block_ = 1;
  std::atomic<int> next_{0};
  int pending_ = 0;
};

/// Step count environments (sim::Plant, sim::Environment or anything with
/// step(thrust, torque) -> StepStatus) by one control period: envs[i].step(thrust[i], torque[i]),
/// status[i] receiving the result (status may be nullptr).
template <typename Env, typename Thrust, typename Torque>
inline void step_batch(BatchStepper& pool, Env* envs, const Thrust* thrust_cmd_N,
                       const Torque* torque_cmd_Nm, StepStatus* status, int count) {
  struct Ctx {
    Env* p;
    const Thrust* t;
    const Torque* q;
    StepStatus* s;
  } ctx{envs, thrust_cmd_N, torque_cmd_Nm, status};
  pool.parallel_for(
      count,
      [](void* c, int b, int e) {
        Ctx& x = *static_cast<Ctx*>(c);
        for (int i = b; i < e; ++i) {
          const StepStatus st = x.p[i].step(x.t[i], x.q[i]);
          if (x.s) x.s[i] = st;
        }
      },
      &ctx);
}

}  // namespace sim
}  // namespace aeromanip
