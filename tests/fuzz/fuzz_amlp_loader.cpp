// libFuzzer target: the AEROMLP weight loader (policy/mlp_format.hpp: parse_mlp_bytes,
// validate_mlp_data, load_policy, serialize_mlp). Each input is parsed as given and once more with
// its trailing CRC-32 recomputed, so mutations reach the fields behind the checksum.
// Properties checked (any violation aborts, which libFuzzer reports as a crash):
//  - a rejected input carries one of the parser's specific error codes and a message;
//  - an accepted input validates, serialises and re-parses to the same data;
//  - loading it into fixed policy types either fails with a load-specific code (dtype, shape,
//    activation, golden mismatch, statistics not representable in the policy's scalar) or yields a
//    policy whose action for any observation is finite.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/mlp_format.hpp"

namespace {

using aeromanip::MlpLoadError;

[[noreturn]] void fail(const char* what, const aeromanip::MlpLoadResult& r) {
  std::fprintf(stderr, "fuzz_amlp_loader: %s (error %d: %s)\n", what, static_cast<int>(r.error),
               r.message.c_str());
  std::abort();
}

bool is_parse_error(MlpLoadError e) {
  switch (e) {
    case MlpLoadError::kTruncated:
    case MlpLoadError::kBadMagic:
    case MlpLoadError::kUnsupportedVersion:
    case MlpLoadError::kBadHeader:
    case MlpLoadError::kTrailingBytes:
    case MlpLoadError::kChecksumMismatch:
    case MlpLoadError::kShapeMismatch:
    case MlpLoadError::kNonFinite:
    case MlpLoadError::kInvalidStatistics:
      return true;
    default:
      return false;
  }
}

bool is_load_error(MlpLoadError e) {
  return e == MlpLoadError::kDtypeMismatch || e == MlpLoadError::kShapeMismatch ||
         e == MlpLoadError::kActivationMismatch || e == MlpLoadError::kGoldenMismatch ||
         e == MlpLoadError::kInvalidStatistics;
}

template <class Policy>
void try_load(const aeromanip::MlpFileData& d) {
  static Policy policy;  // static: the small actor's storage stays off the stack
  const aeromanip::MlpLoadResult r = aeromanip::load_policy(d, policy);
  if (!r.ok()) {
    if (!is_load_error(r.error) || r.message.empty()) fail("unexpected load error", r);
  }
  // Loaded or cleared, the policy must never emit a non-finite action.
  typename Policy::InputVector o = Policy::InputVector::Zero();
  for (int k = 0; k < 3; ++k) {
    const auto out = policy.update(o);
    if (!out.action.allFinite()) fail("non-finite action", r);
    o.setConstant(static_cast<typename Policy::InputVector::Scalar>(k == 0 ? 1e3 : -7.5));
  }
}

void check(const std::uint8_t* data, std::size_t size) {
  aeromanip::MlpFileData d;
  const aeromanip::MlpLoadResult r = aeromanip::parse_mlp_bytes(data, size, d);
  if (!r.ok()) {
    if (!is_parse_error(r.error) || r.message.empty()) fail("unexpected parse error", r);
    return;
  }
  if (!aeromanip::validate_mlp_data(d).ok()) fail("accepted data does not validate", r);
  const std::vector<std::uint8_t> bytes = aeromanip::serialize_mlp(d);
  aeromanip::MlpFileData again;
  const aeromanip::MlpLoadResult r2 = aeromanip::parse_mlp_bytes(bytes.data(), bytes.size(), again);
  if (!r2.ok() || again.sizes != d.sizes || again.weights != d.weights ||
      again.biases != d.biases || again.golden_inputs != d.golden_inputs ||
      again.obs_var != d.obs_var || again.action_low != d.action_low)
    fail("serialise / parse round trip differs", r2);
  try_load<aeromanip::MlpPolicy<float, aeromanip::Activation::kElu, 2, 3, 1>>(d);
  try_load<aeromanip::MlpPolicy<double, aeromanip::Activation::kRelu, 2, 3, 1>>(d);
  try_load<aeromanip::MlpPolicy<float, aeromanip::Activation::kElu, 33, 64, 64, 10>>(d);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check(data, size);
  if (size >= 12) {
    std::vector<std::uint8_t> fixed(data, data + size);
    const std::uint32_t crc = aeromanip::mlp_crc32(fixed.data(), size - 4);
    for (int k = 0; k < 4; ++k) fixed[size - 4 + std::size_t(k)] = std::uint8_t(crc >> (8 * k));
    check(fixed.data(), fixed.size());
  }
  return 0;
}
