// libFuzzer target: the ONNX -> AEROMLP importer (examples/policy_tools/onnx_import.cpp). The
// importer reads a path, so each input is written to a per-process temporary file first.
// Properties checked (any violation aborts):
//  - a rejected input carries one of the importer's specific error codes (kBadHeader for what is
//    not a supported MLP graph, kShapeMismatch, kNonFinite, kInvalidStatistics from validation)
//    and a message;
//  - an accepted model validates and serialises to an AEROMLP image that parses back.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "aeromanip/policy/mlp_format.hpp"
#include "onnx_import.hpp"

namespace {

using aeromanip::MlpLoadError;

[[noreturn]] void fail(const char* what, const aeromanip::MlpLoadResult& r) {
  std::fprintf(stderr, "fuzz_onnx_import: %s (error %d: %s)\n", what, static_cast<int>(r.error),
               r.message.c_str());
  std::abort();
}

const std::string& temp_path() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr ? dir : "/tmp") + "/aeromanip_fuzz_onnx_" +
           std::to_string(static_cast<long>(getpid())) + ".onnx";
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = temp_path();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  aeromanip::MlpFileData d;
  const aeromanip::MlpLoadResult r = policy_tools::import_onnx_mlp(path, d);
  std::remove(path.c_str());
  if (!r.ok()) {
    const bool specific =
        r.error == MlpLoadError::kBadHeader || r.error == MlpLoadError::kShapeMismatch ||
        r.error == MlpLoadError::kNonFinite || r.error == MlpLoadError::kInvalidStatistics;
    if (!specific || r.message.empty()) fail("unexpected import error", r);
    return 0;
  }
  if (!aeromanip::validate_mlp_data(d).ok()) fail("accepted model does not validate", r);
  const std::vector<std::uint8_t> bytes = aeromanip::serialize_mlp(d);
  aeromanip::MlpFileData again;
  const aeromanip::MlpLoadResult r2 = aeromanip::parse_mlp_bytes(bytes.data(), bytes.size(), again);
  if (!r2.ok() || again.sizes != d.sizes) fail("imported model does not round-trip", r2);
  return 0;
}
