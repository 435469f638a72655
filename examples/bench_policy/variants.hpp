#pragma once
// Every variant bench_policy times, as harness Rows over one set of random weights: ours
// (aeromanip::Mlp f32 / f64), the reference implementations, libtorch (when built with it), the
// full 100 Hz policy step, and the small actor. Hold it in a unique_ptr: the rows' calls point
// into it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "harness.hpp"
#include "reference_mlps.hpp"
#ifdef AEROMANIP_BENCH_HAVE_TORCH
#include "torch_baseline.hpp"
#endif
#ifdef AEROMANIP_BENCH_POLICY_STEP
#include "policy_step.hpp"
#endif

namespace bench {

class Variants {
 public:
  Variants()
      : W(random_weights()),
        Ws(random_weights(kSmallSizes, 4)),
        ours_f(std::make_unique<OursF>()),
        ours_d(std::make_unique<OursD>()),
        ours_bf16(std::make_unique<OursBf16>()),
        ours_small(std::make_unique<OursSmall>()),
        naive{&W, {}, {}},
        eig_dyn(W),
        eig_fix(std::make_unique<EigenFixed>(W)) {
    for (int l = 0; l < kLayers; ++l) {
      ours_f->set_layer(l, W.w[std::size_t(l)].data(), W.b[std::size_t(l)].data());
      std::vector<double> wd(W.w[std::size_t(l)].begin(), W.w[std::size_t(l)].end());
      std::vector<double> bd(W.b[std::size_t(l)].begin(), W.b[std::size_t(l)].end());
      ours_d->set_layer(l, wd.data(), bd.data());
      ours_bf16->set_layer(l, W.w[std::size_t(l)].data(), W.b[std::size_t(l)].data());
    }

    std::mt19937 g(7u);
    std::normal_distribution<float> nd(0.0f, 1.0f);
    for (int i = 0; i < 33; ++i) {
      xf[i] = nd(g);
      xd[i] = double(xf[i]);
    }
    rows.push_back({
        "ours f32 (aeromanip::Mlp)",
        "ours_f32_ns",
        [this] {
          ours_f->forward(xf, yf);
          escape(yf);
        },
    });
    rows.push_back({
        "ours bf16 weights, f32 accumulation",
        "ours_f16_ns",
        [this] {
          ours_bf16->forward(xf, yf);
          escape(yf);
        },
    });
    rows.push_back({
        "ours f64",
        "ours_f64_ns",
        [this] {
          ours_d->forward(xd, yd);
          escape(yd);
        },
    });
    rows.push_back({
        "naive loop f32",
        "naive_ns",
        [this] {
          naive.forward(xf, yf);
          escape(yf);
        },
    });
    rows.push_back({
        "Eigen dynamic f32",
        "eigen_dynamic_ns",
        [this] {
          eig_dyn.forward(xf, yf);
          escape(yf);
        },
    });
    rows.push_back({
        "Eigen fixed-size f32 (Map)",
        "eigen_fixed_ns",
        [this] {
          eig_fix->forward(xf, yf);
          escape(yf);
        },
    });
#ifdef AEROMANIP_BENCH_HAVE_TORCH
    std::vector<LayerF32> tl;
    for (int l = 0; l < kLayers; ++l) {
      tl.push_back({kSizes[l], kSizes[l + 1], W.w[std::size_t(l)], W.b[std::size_t(l)]});
    }
    torch_actor = std::make_unique<TorchActor>(tl);
    rows.push_back({
        "libtorch nn::Sequential",
        "libtorch_ns",
        [this] {
          torch_actor->forward_sequential(xf, yf);
          escape(yf);
        },
    });
    rows.push_back({
        "libtorch chained addmm_out",
        "libtorch_addmm_ns",
        [this] {
          torch_actor->forward_addmm(xf, yf);
          escape(yf);
        },
    });
#endif
#ifdef AEROMANIP_BENCH_POLICY_STEP
    step = std::make_unique<PolicyStepBench>(W);
    rows.push_back({
        "100 Hz policy step f32 (obs+norm+MLP+decode)",
        "policy_step_ns",
        [this] { step->run(); },
    });
    rows.push_back({
        "  of which observation (FK) + decode, no MLP",
        "obs_decode_ns",
        [this] { step->run_without_mlp(); },
    });
#endif

    // Second table: the small actor 33-128-128-64-10 (ours vs libtorch), same harness.
    for (int l = 0; l < 4; ++l) {
      ours_small->set_layer(l, Ws.w[std::size_t(l)].data(), Ws.b[std::size_t(l)].data());
    }
    first_small = rows.size();
    rows.push_back({
        "small actor 33-128-128-64-10: ours f32",
        "small_ours_f32_ns",
        [this] {
          ours_small->forward(xf, yf);
          escape(yf);
        },
    });
#ifdef AEROMANIP_BENCH_HAVE_TORCH
    std::vector<LayerF32> tls;
    for (int l = 0; l < 4; ++l) {
      tls.push_back(
          {kSmallSizes[l], kSmallSizes[l + 1], Ws.w[std::size_t(l)], Ws.b[std::size_t(l)]});
    }
    torch_small = std::make_unique<TorchActor>(tls);
    rows.push_back({
        "small actor: libtorch nn::Sequential",
        "small_libtorch_ns",
        [this] {
          torch_small->forward_sequential(xf, yf);
          escape(yf);
        },
    });
#endif
  }
  Variants(const Variants&) = delete;
  Variants& operator=(const Variants&) = delete;

  /// Every f32 variant computes the same network: prints max |diff| to ours f32.
  void print_agreement() {
    float ref[10];
    ours_f->forward(xf, ref);
    std::printf("output agreement with ours f32 (max |diff|):");
    for (std::size_t r = 1; r < rows.size(); ++r) {
      if (rows[r].json_key == "policy_step_ns" || rows[r].json_key == "obs_decode_ns" ||
          r >= first_small) {
        continue;
      }
      std::fill(yf, yf + 10, 0.0f);
      std::fill(yd, yd + 10, 0.0);
      rows[r].call();
      double e = 0.0;
      for (int i = 0; i < 10; ++i) {
        const double v = rows[r].json_key == "ours_f64_ns" ? yd[i] : double(yf[i]);
        e = std::max(e, std::abs(v - double(ref[i])));
      }
      std::printf(" %s %.1e;", rows[r].json_key.c_str(), e);
    }
    std::printf("\n");
  }

  std::string torch_description() const {
#ifdef AEROMANIP_BENCH_HAVE_TORCH
    return torch_actor->description();
#else
    return {};
#endif
  }

  std::vector<Row> rows;
  std::size_t first_small = 0;  ///< rows [first_small, end) are the small actor

 private:
  Weights W, Ws;
  std::unique_ptr<OursF> ours_f;
  std::unique_ptr<OursD> ours_d;
  std::unique_ptr<OursBf16> ours_bf16;
  std::unique_ptr<OursSmall> ours_small;
  Naive naive;
  EigenDynamic eig_dyn;
  std::unique_ptr<EigenFixed> eig_fix;
#ifdef AEROMANIP_BENCH_HAVE_TORCH
  std::unique_ptr<TorchActor> torch_actor, torch_small;
#endif
#ifdef AEROMANIP_BENCH_POLICY_STEP
  std::unique_ptr<PolicyStepBench> step;
#endif
  alignas(64) float xf[33];
  alignas(64) double xd[33];
  alignas(64) float yf[10];
  alignas(64) double yd[10];
};

}  // namespace bench
