#pragma once
// Parsing, serialising, reading and writing AEROMLP weight files. INIT TIME ONLY: std::string,
// std::vector and <fstream>; never call this on a control path.
//
// Format "AEROMLP" version 1 (docs/mlp.md), little-endian, fields packed in this order:
//   char[8]  magic "AEROMLP\0"
//   u32      version (1)
//   u32      dtype of weights and biases: 1 = float32, 2 = float64, 3 = bfloat16 (u16: the upper
//            half of a float32)
//   u32      hidden activation: 0 identity, 1 ReLU, 2 ELU(alpha 1), 3 tanh (output is linear)
//   u32      n_sizes (layers + 1), 2..16;  u32 sizes[n_sizes] each 1..65536
//   u32      flags: bit 0 observation normalisation present, bit 1 action scaling present
//   u32      n_golden (0..256)
//   f64      norm_eps, norm_clip                         (always present)
//   f64      obs_mean[in], obs_var[in]                   (iff flags bit 0)
//   f64      action_low[out], action_high[out]           (iff flags bit 1)
//   f64      golden_tolerance (>= 0)
//   per layer: dtype weight[out][in] (row-major, torch.nn.Linear order), dtype bias[out]
//   per golden: f64 observation[in] (raw, before normalisation), f64 mu[out] (network output
//               before the clamp, computed by the producer, e.g. PyTorch)
//   u32      CRC-32 (IEEE 802.3, as zlib.crc32) of every preceding byte
// The loader re-evaluates every golden observation with our evaluator and requires
// |mu_ours - mu_file| <= golden_tolerance * max(1, |mu_file|) for every component.

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "aeromanip/policy/mlp_codec.hpp"
#include "aeromanip/policy/mlp_file_data.hpp"
#include "aeromanip/policy/mlp_load_error.hpp"

namespace aeromanip {

/// Parse a complete file image. On error `out` is unspecified.
inline MlpLoadResult parse_mlp_bytes(const std::uint8_t* p, std::size_t n, MlpFileData& out) {
  using detail::mlp_fail;
  out = MlpFileData{};
  if (n < 8) return mlp_fail(MlpLoadError::kTruncated, std::to_string(n) + " bytes");
  if (std::memcmp(p, kMlpMagic, 8) != 0) return mlp_fail(MlpLoadError::kBadMagic, "");
  detail::ByteReader r(p + 8, n - 8);
  const auto truncated = [&] {
    return mlp_fail(MlpLoadError::kTruncated, "file has " + std::to_string(n) + " bytes");
  };
  std::uint32_t version = 0, dtype = 0, act = 0, n_sizes = 0, flags = 0, n_golden = 0;
  if (!r.u32(version)) return truncated();
  if (version != kMlpFormatVersion) {
    return mlp_fail(MlpLoadError::kUnsupportedVersion, "version " + std::to_string(version));
  }
  if (!r.u32(dtype) || !r.u32(act) || !r.u32(n_sizes)) return truncated();
  if (dtype < 1u || dtype > 3u) {
    return mlp_fail(MlpLoadError::kBadHeader, "dtype " + std::to_string(dtype));
  }
  if (act > 3u) return mlp_fail(MlpLoadError::kBadHeader, "activation " + std::to_string(act));
  if (n_sizes < 2u || n_sizes > 16u) {
    return mlp_fail(MlpLoadError::kBadHeader, "n_sizes " + std::to_string(n_sizes));
  }
  out.dtype = MlpDtype(dtype);
  out.activation = Activation(act);
  for (std::uint32_t i = 0; i < n_sizes; ++i) {
    std::uint32_t s = 0;
    if (!r.u32(s)) return truncated();
    if (s < 1u || s > 65536u) {
      return mlp_fail(MlpLoadError::kBadHeader, "layer size " + std::to_string(s));
    }
    out.sizes.push_back(int(s));
  }
  if (!r.u32(flags) || !r.u32(n_golden)) return truncated();
  if ((flags & ~3u) != 0u) return mlp_fail(MlpLoadError::kBadHeader, "unknown flags");
  if (n_golden > 256u) return mlp_fail(MlpLoadError::kBadHeader, "too many golden vectors");
  out.has_normalization = (flags & 1u) != 0u;
  out.has_action_scaling = (flags & 2u) != 0u;
  const std::size_t in = std::size_t(out.sizes.front()), nout = std::size_t(out.sizes.back());

  // Expected total size from the header alone: detect truncation / trailing bytes before the
  // checksum so the error says what happened.
  const std::size_t wsize = dtype == 1u ? 4 : (dtype == 2u ? 8 : 2);
  std::size_t expected = 8 + 4 * (6 + std::size_t(n_sizes)) + 16;
  if (out.has_normalization) expected += 16 * in;
  if (out.has_action_scaling) expected += 16 * nout;
  expected += 8;
  for (std::size_t l = 0; l + 1 < out.sizes.size(); ++l) {
    expected += wsize * std::size_t(out.sizes[l + 1]) * std::size_t(out.sizes[l] + 1);
  }
  expected += 8 * std::size_t(n_golden) * (in + nout) + 4;
  if (n < expected) {
    return mlp_fail(
        MlpLoadError::kTruncated,
        "file has " + std::to_string(n) + " bytes, header implies " + std::to_string(expected));
  }
  if (n > expected) {
    return mlp_fail(
        MlpLoadError::kTrailingBytes,
        "file has " + std::to_string(n) + " bytes, header implies " + std::to_string(expected));
  }
  const std::uint32_t stored = std::uint32_t(p[n - 4]) | (std::uint32_t(p[n - 3]) << 8) |
                               (std::uint32_t(p[n - 2]) << 16) | (std::uint32_t(p[n - 1]) << 24);
  const std::uint32_t computed = mlp_crc32(p, n - 4);
  if (stored != computed) {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "stored 0x%08x, computed 0x%08x", stored, computed);
    return mlp_fail(MlpLoadError::kChecksumMismatch, buf);
  }
  if (!r.f64(out.norm_eps) || !r.f64(out.norm_clip)) return truncated();
  if (out.has_normalization && (!r.f64s(out.obs_mean, in) || !r.f64s(out.obs_var, in))) {
    return truncated();
  }
  if (out.has_action_scaling && (!r.f64s(out.action_low, nout) || !r.f64s(out.action_high, nout))) {
    return truncated();
  }
  if (!r.f64(out.golden_tolerance)) return truncated();
  for (std::size_t l = 0; l + 1 < out.sizes.size(); ++l) {
    const std::size_t rows = std::size_t(out.sizes[l + 1]), cols = std::size_t(out.sizes[l]);
    std::vector<double> w(rows * cols), b(rows);
    const auto read = [&r, dtype](double& x) {
      if (dtype == 1u) return r.f32(x);
      if (dtype == 2u) return r.f64(x);
      std::uint16_t h = 0;
      if (!r.u16(h)) return false;
      x = static_cast<double>(bfloat16_to_float(h));
      return true;
    };
    for (auto& x : w) {
      if (!read(x)) return truncated();
    }
    for (auto& x : b) {
      if (!read(x)) return truncated();
    }
    out.weights.push_back(std::move(w));
    out.biases.push_back(std::move(b));
  }
  for (std::uint32_t g = 0; g < n_golden; ++g) {
    std::vector<double> gi, go;
    if (!r.f64s(gi, in) || !r.f64s(go, nout)) return truncated();
    out.golden_inputs.push_back(std::move(gi));
    out.golden_outputs.push_back(std::move(go));
  }
  return validate_mlp_data(out);
}

/// Read and parse a file (whole file in memory; init time).
inline MlpLoadResult read_mlp_file(const std::string& path, MlpFileData& out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return detail::mlp_fail(MlpLoadError::kCannotOpen, path);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)),
                                  std::istreambuf_iterator<char>());
  MlpLoadResult r = parse_mlp_bytes(bytes.data(), bytes.size(), out);
  if (!r.ok()) r.message += " (" + path + ")";
  return r;
}

/// Serialise (weights rounded to d.dtype); appends the CRC. Empty on invalid data.
inline std::vector<std::uint8_t> serialize_mlp(const MlpFileData& d) {
  if (!validate_mlp_data(d).ok()) return {};
  detail::ByteWriter w;
  for (char c : kMlpMagic) w.bytes.push_back(std::uint8_t(c));
  w.u32(kMlpFormatVersion);
  w.u32(std::uint32_t(d.dtype));
  w.u32(std::uint32_t(d.activation));
  w.u32(std::uint32_t(d.sizes.size()));
  for (int s : d.sizes) w.u32(std::uint32_t(s));
  w.u32((d.has_normalization ? 1u : 0u) | (d.has_action_scaling ? 2u : 0u));
  w.u32(std::uint32_t(d.golden_inputs.size()));
  w.f64(d.norm_eps);
  w.f64(d.norm_clip);
  if (d.has_normalization) {
    for (double x : d.obs_mean) w.f64(x);
    for (double x : d.obs_var) w.f64(x);
  }
  if (d.has_action_scaling) {
    for (double x : d.action_low) w.f64(x);
    for (double x : d.action_high) w.f64(x);
  }
  w.f64(d.golden_tolerance);
  for (std::size_t l = 0; l < d.weights.size(); ++l) {
    for (const auto* v : {&d.weights[l], &d.biases[l]}) {
      for (double x : *v) {
        if (d.dtype == MlpDtype::kFloat32) {
          w.f32(static_cast<float>(x));
        } else if (d.dtype == MlpDtype::kFloat64) {
          w.f64(x);
        } else {
          w.u16(bfloat16_from_float(static_cast<float>(x)));
        }
      }
    }
  }
  for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
    for (double x : d.golden_inputs[g]) w.f64(x);
    for (double x : d.golden_outputs[g]) w.f64(x);
  }
  w.u32(mlp_crc32(w.bytes.data(), w.bytes.size()));
  return std::move(w.bytes);
}

inline bool write_mlp_file(const std::string& path, const MlpFileData& d) {
  const std::vector<std::uint8_t> bytes = serialize_mlp(d);
  if (bytes.empty()) return false;
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  return bool(f);
}

}  // namespace aeromanip
