#pragma once
// Errors of the AEROMLP weight-file loader (policy/mlp_file_io.hpp, policy/mlp_load.hpp): one
// code per way a file or a load can fail, and the result type every loader function returns.
// INIT TIME ONLY (std::string).

#include <string>
#include <vector>

namespace aeromanip {

/// Why a weight file or a load failed (kOk: it did not).
enum class MlpLoadError {
  /// Success.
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

/// A short English description of the error code.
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

/// Result of a loader function: an error code and a message saying what failed.
struct MlpLoadResult {
  /// kOk on success.
  MlpLoadError error = MlpLoadError::kOk;
  /// What failed, starting with to_string(error); empty on success.
  std::string message;
  /// True on success.
  bool ok() const noexcept { return error == MlpLoadError::kOk; }
};

namespace detail {

inline std::string mlp_sizes_string(const std::vector<int>& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) out += (i ? "-" : "") + std::to_string(s[i]);
  return out;
}

inline MlpLoadResult mlp_fail(MlpLoadError e, const std::string& what) {
  return {e, std::string(to_string(e)) + ": " + what};
}

}  // namespace detail

}  // namespace aeromanip
