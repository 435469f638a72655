#pragma once
// Shared helpers of the MLP tests: the PyTorch reference samples (tests/data/policy/*_io_*.bin,
// written by make_fixtures.py) and an a-priori forward error bound used as the tolerance.
//
// Tolerance (docs/mlp.md, "Correctness"): with unit round-off u (2^-24 float, 2^-53 double) and
// gamma_n = n u / (1 - n u), any evaluation order of a K-term dot product plus bias, with or
// without FMA, satisfies |fl(w.x + b) - (w.x + b)| <= gamma_{K+1} (|w|.|x| + |b|) (Higham, Accuracy
// and Stability of Numerical Algorithms, 3.1). Propagated through the layers with input error e:
//   e_y = |W| e + gamma_{K+1} (|W| (|x| + e) + |b|),
//   e_elu = e_y + 8 u |elu(y)| + 2 u              (ELU is 1-Lipschitz; expm1 / exp - 1 round-off),
// starting from e_0 = 3 u |x_n| for the normalisation (subtract, divide; the denominator
// sqrt(var + eps) is computed in Scalar by both sides). PyTorch and we each stay within e_L of the
// exact result, so |ours - torch| <= 2 e_L component-wise: that is the test tolerance. It is
// computed per sample and per output from the actual weights and activations.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "aeromanip/policy/mlp_format.hpp"

#ifndef AEROMANIP_POLICY_DATA_DIR
#error "AEROMANIP_POLICY_DATA_DIR must name tests/data/policy"
#endif

namespace mlp_test {

inline std::string data_path(const std::string& name) {
  return std::string(AEROMANIP_POLICY_DATA_DIR) + "/" + name;
}

struct Sample {
  std::vector<double> obs, mu, action;
};

/// Reads an io file: u32 n, in, out; per sample f64 obs[in], mu[out], action[out].
inline std::vector<Sample> read_io(const std::string& name) {
  std::ifstream f(data_path(name), std::ios::binary);
  std::vector<Sample> out;
  std::uint32_t h[3] = {0, 0, 0};
  if (!f.read(reinterpret_cast<char*>(h), sizeof(h))) return out;
  for (std::uint32_t s = 0; s < h[0]; ++s) {
    Sample x;
    x.obs.resize(h[1]);
    x.mu.resize(h[2]);
    x.action.resize(h[2]);
    f.read(reinterpret_cast<char*>(x.obs.data()), std::streamsize(8 * h[1]));
    f.read(reinterpret_cast<char*>(x.mu.data()), std::streamsize(8 * h[2]));
    f.read(reinterpret_cast<char*>(x.action.data()), std::streamsize(8 * h[2]));
    if (!f) return {};
    out.push_back(std::move(x));
  }
  return out;
}

inline std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(f)),
                                   std::istreambuf_iterator<char>());
}

/// Per-output bound e_L (see the header comment) of a Scalar evaluation of the policy mu(obs).
template <typename Scalar>
std::vector<double> forward_error_bound(const aeromanip::MlpFileData& d,
                                        const std::vector<double>& obs) {
  using std::abs;
  const double u = double(std::numeric_limits<Scalar>::epsilon()) / 2.0;
  const auto gamma = [u](std::size_t n) { return double(n) * u / (1.0 - double(n) * u); };
  const std::size_t in = std::size_t(d.sizes.front());
  std::vector<double> x(in), e(in);
  for (std::size_t i = 0; i < in; ++i) {
    double xn = obs[i];
    if (d.has_normalization) {
      const Scalar denom =
          std::sqrt(static_cast<Scalar>(d.obs_var[i]) + static_cast<Scalar>(d.norm_eps));
      xn = (obs[i] - double(static_cast<Scalar>(d.obs_mean[i]))) / double(denom);
      xn = std::min(std::max(xn, -d.norm_clip), d.norm_clip);
    }
    x[i] = xn;
    e[i] = 3.0 * u * abs(xn);
  }
  for (std::size_t l = 0; l + 1 < d.sizes.size(); ++l) {
    const std::size_t K = std::size_t(d.sizes[l]), R = std::size_t(d.sizes[l + 1]);
    std::vector<double> y(R), ey(R);
    for (std::size_t r = 0; r < R; ++r) {
      double s = d.biases[l][r], we = 0.0, wx = abs(d.biases[l][r]);
      for (std::size_t k = 0; k < K; ++k) {
        const double w = d.weights[l][r * K + k];
        s += w * x[k];
        we += abs(w) * e[k];
        wx += abs(w) * (abs(x[k]) + e[k]);
      }
      y[r] = s;
      ey[r] = we + gamma(K + 1) * wx;
    }
    if (l + 2 < d.sizes.size()) {  // hidden layer: ELU
      for (std::size_t r = 0; r < R; ++r) {
        y[r] = y[r] > 0.0 ? y[r] : std::expm1(y[r]);
        ey[r] += 8.0 * u * abs(y[r]) + 2.0 * u;
      }
    }
    x.swap(y);
    e.swap(ey);
  }
  return e;
}

/// Statistical error scale (standard deviation) of a Scalar evaluation, for a TIGHT second
/// check. Rounding errors modelled as independent, mean zero, variance u^2 / 3 per operation
/// (Higham & Mary, SIAM J. Sci. Comput. 41(5), 2019): a (K+1)-term sum contributes variance
/// (K+1) u^2 / 3 (sum |w x| + |b|)^2 at most, and incoming errors propagate through W (signed),
/// not |W|: var_y = sum_k W_rk^2 var_k + local; ELU is 1-Lipschitz (+ its own u^2 / 3 |elu|^2).
/// |ours - torch| <= 8 sqrt(2) sigma then fails with probability ~1e-15 per output for honest
/// round-off, while any real discrepancy (wrong eps, clamp, activation, a flipped weight) is orders
/// of magnitude larger.
template <typename Scalar>
std::vector<double> forward_error_sigma(const aeromanip::MlpFileData& d,
                                        const std::vector<double>& obs) {
  using std::abs;
  const double u = double(std::numeric_limits<Scalar>::epsilon()) / 2.0;
  const double u2 = u * u / 3.0;
  const std::size_t in = std::size_t(d.sizes.front());
  std::vector<double> x(in), v(in);
  for (std::size_t i = 0; i < in; ++i) {
    double xn = obs[i];
    if (d.has_normalization) {
      const Scalar denom =
          std::sqrt(static_cast<Scalar>(d.obs_var[i]) + static_cast<Scalar>(d.norm_eps));
      xn = (obs[i] - double(static_cast<Scalar>(d.obs_mean[i]))) / double(denom);
      xn = std::min(std::max(xn, -d.norm_clip), d.norm_clip);
    }
    x[i] = xn;
    v[i] = 2.0 * u2 * xn * xn;  // subtract + divide
  }
  for (std::size_t l = 0; l + 1 < d.sizes.size(); ++l) {
    const std::size_t K = std::size_t(d.sizes[l]), R = std::size_t(d.sizes[l + 1]);
    std::vector<double> y(R), vy(R);
    for (std::size_t r = 0; r < R; ++r) {
      double s = d.biases[l][r], wv = 0.0, wx = abs(d.biases[l][r]);
      for (std::size_t k = 0; k < K; ++k) {
        const double w = d.weights[l][r * K + k];
        s += w * x[k];
        wv += w * w * v[k];
        wx += abs(w * x[k]);
      }
      y[r] = s;
      vy[r] = wv + double(K + 1) * u2 * wx * wx;
    }
    if (l + 2 < d.sizes.size()) {
      for (std::size_t r = 0; r < R; ++r) {
        y[r] = y[r] > 0.0 ? y[r] : std::expm1(y[r]);
        vy[r] += 4.0 * u2 * (y[r] * y[r] + 1.0);  // expm1 / exp - 1 round-off, relative + absolute
      }
    }
    x.swap(y);
    v.swap(vy);
  }
  for (double& e : v) e = std::sqrt(e);
  return v;
}

}  // namespace mlp_test
