#pragma once
// Weight file format of the static MLP policy (policy/mlp.hpp), its loader, writer and the
// exporter to a C++ header of constexpr arrays. INIT TIME ONLY: this header uses std::string,
// std::vector and <fstream> and must not be called on a control path; the evaluator it fills
// (MlpPolicy) is heap-free.
//
// Format "AEROMLP" version 1 (docs/mlp.md), little-endian, fields packed in this order:
//   char[8]  magic "AEROMLP\0"
//   u32      version (1)
//   u32      dtype of weights: 1 = float32, 2 = float64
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

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "aeromanip/policy/mlp.hpp"

namespace aeromanip {

enum class MlpDtype : std::uint32_t { kFloat32 = 1, kFloat64 = 2 };

enum class MlpLoadError {
  kOk = 0,
  kCannotOpen,          ///< missing or unreadable file
  kTruncated,           ///< shorter than its header says
  kBadMagic,            ///< not an AEROMLP file
  kUnsupportedVersion,  ///< version other than 1
  kBadHeader,           ///< impossible dtype / activation / sizes / counts / flags
  kTrailingBytes,       ///< longer than its header says
  kChecksumMismatch,    ///< CRC-32 differs: corrupted contents
  kDtypeMismatch,       ///< file dtype differs from the evaluator's Scalar
  kShapeMismatch,       ///< layer sizes differ from the evaluator's template parameters
  kActivationMismatch,  ///< hidden activation differs from the evaluator's
  kNonFinite,           ///< NaN / Inf in weights, statistics or goldens
  kInvalidStatistics,   ///< negative variance, eps <= 0, clip <= 0, low > high, tolerance < 0
  kGoldenMismatch,      ///< a golden vector does not reproduce
};

inline const char* to_string(MlpLoadError e) noexcept {
  switch (e) {
    case MlpLoadError::kOk:
      return "ok";
    case MlpLoadError::kCannotOpen:
      return "cannot open file";
    case MlpLoadError::kTruncated:
      return "file truncated";
    case MlpLoadError::kBadMagic:
      return "bad magic (not an AEROMLP file)";
    case MlpLoadError::kUnsupportedVersion:
      return "unsupported version";
    case MlpLoadError::kBadHeader:
      return "invalid header";
    case MlpLoadError::kTrailingBytes:
      return "trailing bytes after checksum";
    case MlpLoadError::kChecksumMismatch:
      return "checksum mismatch (corrupt file)";
    case MlpLoadError::kDtypeMismatch:
      return "dtype mismatch";
    case MlpLoadError::kShapeMismatch:
      return "layer sizes mismatch";
    case MlpLoadError::kActivationMismatch:
      return "activation mismatch";
    case MlpLoadError::kNonFinite:
      return "non-finite value";
    case MlpLoadError::kInvalidStatistics:
      return "invalid statistics";
    case MlpLoadError::kGoldenMismatch:
      return "golden vector mismatch";
  }
  return "unknown error";
}

struct MlpLoadResult {
  MlpLoadError error = MlpLoadError::kOk;
  std::string message;
  bool ok() const noexcept { return error == MlpLoadError::kOk; }
};

/// Everything a file holds, in double (exact for float32 weights).
struct MlpFileData {
  MlpDtype dtype = MlpDtype::kFloat32;
  Activation activation = Activation::kElu;
  std::vector<int> sizes;                    ///< input, hidden..., output
  std::vector<std::vector<double>> weights;  ///< per layer, row-major [out][in]
  std::vector<std::vector<double>> biases;   ///< per layer, [out]
  bool has_normalization = false;
  double norm_eps = 1e-5;
  double norm_clip = 5.0;
  std::vector<double> obs_mean, obs_var;  ///< [in] each, iff has_normalization
  bool has_action_scaling = false;
  std::vector<double> action_low, action_high;  ///< [out] each, iff has_action_scaling
  double golden_tolerance = 0.0;
  std::vector<std::vector<double>> golden_inputs;   ///< raw observations [in]
  std::vector<std::vector<double>> golden_outputs;  ///< mu [out]
};

constexpr std::uint32_t kMlpFormatVersion = 1;
constexpr char kMlpMagic[8] = {'A', 'E', 'R', 'O', 'M', 'L', 'P', '\0'};

namespace detail {

inline std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

inline std::string mlp_sizes_string(const std::vector<int>& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) out += (i ? "-" : "") + std::to_string(s[i]);
  return out;
}

inline MlpLoadResult mlp_fail(MlpLoadError e, const std::string& what) {
  return {e, std::string(to_string(e)) + ": " + what};
}

class ByteReader {
 public:
  ByteReader(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  bool u32(std::uint32_t& v) {
    if (pos_ + 4 > n_) return false;
    v = std::uint32_t(p_[pos_]) | (std::uint32_t(p_[pos_ + 1]) << 8) |
        (std::uint32_t(p_[pos_ + 2]) << 16) | (std::uint32_t(p_[pos_ + 3]) << 24);
    pos_ += 4;
    return true;
  }
  bool f64(double& v) {
    if (pos_ + 8 > n_) return false;
    std::uint64_t b = 0;
    for (int i = 7; i >= 0; --i) b = (b << 8) | p_[pos_ + std::size_t(i)];
    std::memcpy(&v, &b, 8);
    pos_ += 8;
    return true;
  }
  bool f32(double& v) {
    std::uint32_t b = 0;
    if (!u32(b)) return false;
    float f = 0.0f;
    std::memcpy(&f, &b, 4);
    v = static_cast<double>(f);
    return true;
  }
  bool f64s(std::vector<double>& v, std::size_t count) {
    v.resize(count);
    for (auto& x : v) {
      if (!f64(x)) return false;
    }
    return true;
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

class ByteWriter {
 public:
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes.push_back(std::uint8_t((v >> (8 * i)) & 0xFFu));
  }
  void f64(double v) {
    std::uint64_t b = 0;
    std::memcpy(&b, &v, 8);
    for (int i = 0; i < 8; ++i) bytes.push_back(std::uint8_t((b >> (8 * i)) & 0xFFu));
  }
  void f32(float v) {
    std::uint32_t b = 0;
    std::memcpy(&b, &v, 4);
    u32(b);
  }
  std::vector<std::uint8_t> bytes;
};

inline bool all_finite_values(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace detail

/// CRC-32 (IEEE, reflected, as zlib.crc32) of a byte range.
inline std::uint32_t mlp_crc32(const std::uint8_t* p, std::size_t n) {
  return detail::crc32_update(0u, p, n);
}

/// Structural and numerical consistency of in-memory data (what the writer requires and the
/// parser guarantees).
inline MlpLoadResult validate_mlp_data(const MlpFileData& d) {
  using detail::mlp_fail;
  if (d.dtype != MlpDtype::kFloat32 && d.dtype != MlpDtype::kFloat64) {
    return mlp_fail(MlpLoadError::kBadHeader, "dtype must be 1 (float32) or 2 (float64)");
  }
  if (std::uint32_t(d.activation) > 3u) {
    return mlp_fail(MlpLoadError::kBadHeader, "activation must be 0..3");
  }
  if (d.sizes.size() < 2 || d.sizes.size() > 16) {
    return mlp_fail(MlpLoadError::kBadHeader, "need 2..16 layer sizes");
  }
  for (int s : d.sizes) {
    if (s < 1 || s > 65536) return mlp_fail(MlpLoadError::kBadHeader, "layer size out of range");
  }
  const std::size_t layers = d.sizes.size() - 1;
  const std::size_t in = std::size_t(d.sizes.front());
  const std::size_t out = std::size_t(d.sizes.back());
  if (d.weights.size() != layers || d.biases.size() != layers) {
    return mlp_fail(MlpLoadError::kShapeMismatch, "weights/biases per layer missing");
  }
  for (std::size_t l = 0; l < layers; ++l) {
    const std::size_t r = std::size_t(d.sizes[l + 1]), c = std::size_t(d.sizes[l]);
    if (d.weights[l].size() != r * c || d.biases[l].size() != r) {
      return mlp_fail(MlpLoadError::kShapeMismatch,
                      "layer " + std::to_string(l) + " has the wrong number of parameters");
    }
    if (!detail::all_finite_values(d.weights[l]) || !detail::all_finite_values(d.biases[l])) {
      return mlp_fail(MlpLoadError::kNonFinite, "layer " + std::to_string(l));
    }
  }
  if (!std::isfinite(d.norm_eps) || !std::isfinite(d.norm_clip)) {
    return mlp_fail(MlpLoadError::kNonFinite, "normalisation eps/clip");
  }
  if (d.has_normalization) {
    if (d.obs_mean.size() != in || d.obs_var.size() != in) {
      return mlp_fail(MlpLoadError::kShapeMismatch, "normalisation statistics size");
    }
    if (!detail::all_finite_values(d.obs_mean) || !detail::all_finite_values(d.obs_var)) {
      return mlp_fail(MlpLoadError::kNonFinite, "normalisation statistics");
    }
    for (double v : d.obs_var) {
      if (v < 0.0) return mlp_fail(MlpLoadError::kInvalidStatistics, "negative variance");
    }
    if (!(d.norm_eps > 0.0) || !(d.norm_clip > 0.0)) {
      return mlp_fail(MlpLoadError::kInvalidStatistics, "eps and clip must be positive");
    }
  }
  if (d.has_action_scaling) {
    if (d.action_low.size() != out || d.action_high.size() != out) {
      return mlp_fail(MlpLoadError::kShapeMismatch, "action scaling size");
    }
    if (!detail::all_finite_values(d.action_low) || !detail::all_finite_values(d.action_high)) {
      return mlp_fail(MlpLoadError::kNonFinite, "action scaling");
    }
    for (std::size_t i = 0; i < out; ++i) {
      if (d.action_low[i] > d.action_high[i]) {
        return mlp_fail(MlpLoadError::kInvalidStatistics, "action low > high");
      }
    }
  }
  if (!std::isfinite(d.golden_tolerance)) {
    return mlp_fail(MlpLoadError::kNonFinite, "golden tolerance");
  }
  if (d.golden_tolerance < 0.0) {
    return mlp_fail(MlpLoadError::kInvalidStatistics, "negative golden tolerance");
  }
  if (d.golden_inputs.size() != d.golden_outputs.size() || d.golden_inputs.size() > 256) {
    return mlp_fail(MlpLoadError::kBadHeader, "golden count");
  }
  for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
    if (d.golden_inputs[g].size() != in || d.golden_outputs[g].size() != out) {
      return mlp_fail(MlpLoadError::kShapeMismatch, "golden vector size");
    }
    if (!detail::all_finite_values(d.golden_inputs[g]) ||
        !detail::all_finite_values(d.golden_outputs[g])) {
      return mlp_fail(MlpLoadError::kNonFinite, "golden vector " + std::to_string(g));
    }
  }
  return {};
}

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
  if (dtype != 1u && dtype != 2u) {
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
  const std::size_t wsize = dtype == 1u ? 4 : 8;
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
    for (auto& x : w) {
      if (!(dtype == 1u ? r.f32(x) : r.f64(x))) return truncated();
    }
    for (auto& x : b) {
      if (!(dtype == 1u ? r.f32(x) : r.f64(x))) return truncated();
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
        } else {
          w.f64(x);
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

/// Largest |mu_policy - mu_golden| / max(1, |mu_golden|) over all goldens (0 when none).
template <class Policy>
double golden_error(const MlpFileData& d, const Policy& policy) {
  using S = typename Policy::Observation::Scalar;
  double worst = 0.0;
  for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
    typename Policy::Observation o;
    for (int i = 0; i < Policy::kInputs; ++i)
      o(i) = static_cast<S>(d.golden_inputs[g][std::size_t(i)]);
    const typename Policy::Action mu = policy.mu(o);
    for (int i = 0; i < Policy::kOutputs; ++i) {
      const double ref = d.golden_outputs[g][std::size_t(i)];
      const double e = std::abs(static_cast<double>(mu(i)) - ref) / std::max(1.0, std::abs(ref));
      worst = std::isfinite(e) ? std::max(worst, e) : std::numeric_limits<double>::infinity();
    }
  }
  return worst;
}

/// Copy parsed data into a static-size policy (MlpPolicy<Scalar, Act, Sizes...>) after checking
/// dtype, activation and shape, then re-evaluate the goldens. On any error the policy's network
/// is zeroed and its normaliser / scaling reset (output: the centre of the action range).
template <class Policy>
MlpLoadResult load_policy(const MlpFileData& d, Policy& policy) {
  using detail::mlp_fail;
  using S = typename Policy::Observation::Scalar;
  using Net = typename Policy::Network;
  const auto clear = [&policy] {
    for (int l = 0; l < Net::kLayers; ++l) {
      const std::size_t r = std::size_t(Net::kSizes[std::size_t(l + 1)]);
      const std::size_t c = std::size_t(Net::kSizes[std::size_t(l)]);
      std::vector<S> zw(r * c, S(0)), zb(r, S(0));
      policy.network().set_layer(l, zw.data(), zb.data());
    }
    policy.normalizer().set_identity();
    policy.scaling().set_identity();
    policy.reset();
  };
  MlpLoadResult v = validate_mlp_data(d);
  if (!v.ok()) return v;
  const MlpDtype want = std::is_same<S, float>::value ? MlpDtype::kFloat32 : MlpDtype::kFloat64;
  if (d.dtype != want) {
    return mlp_fail(MlpLoadError::kDtypeMismatch,
                    std::string("file is ") +
                        (d.dtype == MlpDtype::kFloat32 ? "float32" : "float64") +
                        ", evaluator is " + (want == MlpDtype::kFloat32 ? "float32" : "float64"));
  }
  const std::vector<int> expect(Net::kSizes.begin(), Net::kSizes.end());
  if (d.sizes != expect) {
    return mlp_fail(MlpLoadError::kShapeMismatch, "file has " + detail::mlp_sizes_string(d.sizes) +
                                                      ", evaluator expects " +
                                                      detail::mlp_sizes_string(expect));
  }
  if (d.activation != Net::kActivation) {
    return mlp_fail(MlpLoadError::kActivationMismatch,
                    "file has " + std::to_string(std::uint32_t(d.activation)) + ", evaluator " +
                        std::to_string(std::uint32_t(Net::kActivation)));
  }
  for (int l = 0; l < Net::kLayers; ++l) {
    std::vector<S> w(d.weights[std::size_t(l)].size()), b(d.biases[std::size_t(l)].size());
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = static_cast<S>(d.weights[std::size_t(l)][i]);
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<S>(d.biases[std::size_t(l)][i]);
    policy.network().set_layer(l, w.data(), b.data());
  }
  if (d.has_normalization) {
    if (!policy.normalizer().set(d.obs_mean.data(), d.obs_var.data(), d.norm_eps, d.norm_clip)) {
      clear();
      return mlp_fail(MlpLoadError::kInvalidStatistics,
                      "normalisation statistics not representable in the evaluator's scalar");
    }
  } else {
    policy.normalizer().set_identity();
  }
  if (d.has_action_scaling) {
    if (!policy.scaling().set(d.action_low.data(), d.action_high.data())) {
      clear();
      return mlp_fail(MlpLoadError::kInvalidStatistics,
                      "action range not representable in the evaluator's scalar");
    }
  } else {
    policy.scaling().set_identity();
  }
  policy.reset();
  const double err = golden_error(d, policy);
  if (!(err <= d.golden_tolerance)) {
    clear();
    char buf[128];
    std::snprintf(buf, sizeof(buf), "relative error %.3g exceeds tolerance %.3g", err,
                  d.golden_tolerance);
    return mlp_fail(MlpLoadError::kGoldenMismatch, buf);
  }
  return {};
}

/// Read, parse and load a file into a policy (see load_policy).
template <class Policy>
MlpLoadResult load_policy_file(const std::string& path, Policy& policy) {
  MlpFileData d;
  MlpLoadResult r = read_mlp_file(path, d);
  if (!r.ok()) return r;
  r = load_policy(d, policy);
  if (!r.ok()) r.message += " (" + path + ")";
  return r;
}

namespace detail {
inline void append_array(std::string& s, const char* type, const std::string& name,
                         const std::vector<double>& v, bool as_float) {
  s += "constexpr " + std::string(type) + " " + name + "[" +
       std::to_string(v.empty() ? 1 : v.size()) + "] = {";
  char buf[40];
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i % 6 == 0) s += "\n    ";
    if (as_float) {
      std::snprintf(buf, sizeof(buf), "%.9gf", static_cast<double>(static_cast<float>(v[i])));
    } else {
      std::snprintf(buf, sizeof(buf), "%.17g", v[i]);
    }
    std::string t(buf);
    if (t.find_first_of(".eE") == std::string::npos) {  // integral value: make it a literal of type
      if (as_float)
        t.insert(t.size() - 1, ".0");
      else
        t += ".0";
    }
    s += t + ",";
  }
  if (v.empty()) s += "0";
  s += "\n};\n";
}
}  // namespace detail

/// A self-contained C++17 header (needs only aeromanip/policy/mlp.hpp) with the network as
/// constexpr arrays in namespace `ns`, and `template <class Policy> bool load(Policy&) noexcept`
/// that fills an MlpPolicy of the right type (checked at compile time) and re-evaluates the
/// goldens (returns false on mismatch). For firmware without a file system.
inline std::string export_cpp_header(const MlpFileData& d, const std::string& ns,
                                     const std::string& source_note = "") {
  if (!validate_mlp_data(d).ok()) return {};
  const bool f32 = d.dtype == MlpDtype::kFloat32;
  const char* wt = f32 ? "float" : "double";
  std::string s;
  s += "#pragma once\n// Generated by aeromanip::export_cpp_header";
  if (!source_note.empty()) s += " from " + source_note;
  s += ". Do not edit.\n// MLP " + detail::mlp_sizes_string(d.sizes) +
       ", weights row-major [out][in] (torch.nn.Linear order); see docs/mlp.md.\n"
       "#include <cstddef>\n\n#include \"aeromanip/policy/mlp.hpp\"\n\nnamespace " +
       ns + " {\n\n";
  s += "constexpr int kNumSizes = " + std::to_string(d.sizes.size()) + ";\n";
  s += "constexpr int kSizes[kNumSizes] = {";
  for (std::size_t i = 0; i < d.sizes.size(); ++i)
    s += (i ? ", " : "") + std::to_string(d.sizes[i]);
  s += "};\nconstexpr aeromanip::Activation kActivation = static_cast<aeromanip::Activation>(" +
       std::to_string(std::uint32_t(d.activation)) + "u);\n";
  s += std::string("using WeightScalar = ") + wt + ";\n\n";
  for (std::size_t l = 0; l < d.weights.size(); ++l) {
    detail::append_array(s, wt, "kWeight" + std::to_string(l), d.weights[l], f32);
    detail::append_array(s, wt, "kBias" + std::to_string(l), d.biases[l], f32);
  }
  s += std::string("\nconstexpr bool kHasNormalization = ") +
       (d.has_normalization ? "true" : "false") + ";\n";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", d.norm_eps);
  s += "constexpr double kNormEps = " + std::string(buf) + ";\n";
  std::snprintf(buf, sizeof(buf), "%.17g", d.norm_clip);
  s += "constexpr double kNormClip = " + std::string(buf) + ";\n";
  detail::append_array(s, "double", "kObsMean", d.obs_mean, false);
  detail::append_array(s, "double", "kObsVar", d.obs_var, false);
  s += std::string("constexpr bool kHasActionScaling = ") +
       (d.has_action_scaling ? "true" : "false") + ";\n";
  detail::append_array(s, "double", "kActionLow", d.action_low, false);
  detail::append_array(s, "double", "kActionHigh", d.action_high, false);
  std::snprintf(buf, sizeof(buf), "%.17g", d.golden_tolerance);
  s += "constexpr double kGoldenTolerance = " + std::string(buf) + ";\n";
  s += "constexpr int kGoldenCount = " + std::to_string(d.golden_inputs.size()) + ";\n";
  std::vector<double> gi, go;
  for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
    gi.insert(gi.end(), d.golden_inputs[g].begin(), d.golden_inputs[g].end());
    go.insert(go.end(), d.golden_outputs[g].begin(), d.golden_outputs[g].end());
  }
  detail::append_array(s, "double", "kGoldenInput", gi, false);
  detail::append_array(s, "double", "kGoldenOutput", go, false);
  s += R"(
template <class Policy>
constexpr bool matches() {
  using Net = typename Policy::Network;
  if (int(Net::kSizes.size()) != kNumSizes || Net::kActivation != kActivation) return false;
  for (int i = 0; i < kNumSizes; ++i) {
    if (Net::kSizes[std::size_t(i)] != kSizes[i]) return false;
  }
  return true;
}

/// Fill `policy` (an aeromanip::MlpPolicy of exactly this shape and scalar) and re-evaluate the
/// goldens: false when one does not reproduce (the policy then holds the weights anyway: do not
/// fly it). No heap, no exceptions.
template <class Policy>
bool load(Policy& policy) noexcept {
  static_assert(matches<Policy>(), "policy shape or activation differs from the exported network");
  using S = typename Policy::Observation::Scalar;
  static_assert(sizeof(S) == sizeof(WeightScalar), "policy scalar differs from the exported dtype");
)";
  for (std::size_t l = 0; l < d.weights.size(); ++l) {
    s += "  policy.network().set_layer(" + std::to_string(l) + ", kWeight" + std::to_string(l) +
         ", kBias" + std::to_string(l) + ");\n";
  }
  s += R"(  if (kHasNormalization) {
    policy.normalizer().set(kObsMean, kObsVar, kNormEps, kNormClip);
  } else {
    policy.normalizer().set_identity();
  }
  if (kHasActionScaling) {
    policy.scaling().set(kActionLow, kActionHigh);
  } else {
    policy.scaling().set_identity();
  }
  policy.reset();
  constexpr int kIn = kSizes[0];
  constexpr int kOut = kSizes[kNumSizes - 1];
  for (int g = 0; g < kGoldenCount; ++g) {
    typename Policy::Observation o;
    for (int i = 0; i < kIn; ++i) o(i) = static_cast<S>(kGoldenInput[g * kIn + i]);
    const typename Policy::Action mu = policy.mu(o);
    for (int i = 0; i < kOut; ++i) {
      const double ref = kGoldenOutput[g * kOut + i];
      const double scale = ref > 1.0 ? ref : (ref < -1.0 ? -ref : 1.0);
      const double e = static_cast<double>(mu(i)) - ref;
      if (!(e <= kGoldenTolerance * scale && -e <= kGoldenTolerance * scale)) return false;
    }
  }
  return true;
}

}  // namespace )" +
       ns + "\n";
  return s;
}

}  // namespace aeromanip
