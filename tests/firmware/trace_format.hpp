#pragma once
// File formats of the firmware replay (docs/firmware.md), shared by the trace generator, the host
// replay and the Cortex-M7 harness.
//
// Trace (tests/data/firmware/*.trace), little-endian:
//   char[8] "AMFWTRC1", u32 version (1), u32 floats per sample (25), u32 sample count n,
//   u32 ticks per policy step (3), then n samples of 25 float32 in FirmwareSample order.
// Commands (what a replay writes), text, one line per tick:
//   "c" then the 28 words of FirmwareCommands as 8-digit hexadecimal numbers (IEEE-754 bit
//   patterns of the 27 floats, then the status word), separated by single spaces.
#include <cstdint>

namespace aeromanip_fw {

constexpr char kTraceMagic[8] = {'A', 'M', 'F', 'W', 'T', 'R', 'C', '1'};
constexpr std::uint32_t kTraceVersion = 1;
constexpr int kTraceHeaderBytes = 24;
constexpr int kCommandWords = 28;  ///< 27 floats + the status word

/// Header fields from the first kTraceHeaderBytes bytes; false when it is not a valid trace of
/// this version.
inline bool parse_trace_header(const unsigned char* h, std::uint32_t& n_samples) noexcept {
  for (int i = 0; i < 8; ++i)
    if (h[i] != static_cast<unsigned char>(kTraceMagic[i])) return false;
  const auto u32 = [h](int off) {
    return std::uint32_t(h[off]) | (std::uint32_t(h[off + 1]) << 8) |
           (std::uint32_t(h[off + 2]) << 16) | (std::uint32_t(h[off + 3]) << 24);
  };
  if (u32(8) != kTraceVersion || u32(12) != 25u || u32(20) != 3u) return false;
  n_samples = u32(16);
  return n_samples > 0u;
}

/// Writes the command line for `words` (28 words) into `out` (at least 28 * 9 + 2 bytes);
/// returns its length including the final newline.
inline int format_command_line(const std::uint32_t* words, char* out) noexcept {
  constexpr char kHex[] = "0123456789abcdef";
  int n = 0;
  out[n++] = 'c';
  for (int w = 0; w < kCommandWords; ++w) {
    out[n++] = ' ';
    for (int k = 7; k >= 0; --k) out[n++] = kHex[(words[w] >> (4 * k)) & 0xFu];
  }
  out[n++] = '\n';
  return n;
}

}  // namespace aeromanip_fw
