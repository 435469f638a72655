// Host replay of a firmware trace through the same firmware_step() source the Cortex-M7 image
// runs, and the comparison of the two command streams:
//   firmware_replay_host TRACE OUT.txt                 writes the host commands
//   firmware_replay_host TRACE OUT.txt --compare FILE  also compares FILE (the QEMU image's
//                                                      commands) with them and fails outside
//                                                      the bound below
// Bound: both sides compile the same source in float with -ffp-contract=off, Eigen unvectorised
// and the same MLP panel width, so every +, -, *, / and sqrt is the same IEEE-754 single-precision
// operation in the same order; only the transcendental functions (expf, expm1f, sinf, cosf, tanf,
// atan2f, remainderf) come from different C libraries (glibc here, newlib on the target), each
// within about 1 ulp of the exact value. An ulp-level difference inside the 100 Hz path moves
// the decoded action and the attitude set point by ~1e-7 relative, and the inner loop is fed
// the recorded measurements (open loop), so the difference cannot grow through the plant; it
// can only pass through the filters and integrators of the estimator controller, which are
// stable. We require every command to agree within 1e-4 * (1 + |host|) (rotor thrust in N,
// torques in N m, actions in their units): three orders of magnitude above the ulp-level
// differences we expect, three below any physically meaningful command change. The status words
// must agree exactly. The measured maximum difference is printed (and reported in
// docs/firmware.md); bit-identical streams print 0.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "firmware_step.hpp"
#include "trace_format.hpp"

namespace {

constexpr double kRelTol = 1e-4;

bool read_file(const char* path, std::vector<unsigned char>& out) {
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) return false;
  unsigned char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) out.insert(out.end(), buf, buf + n);
  std::fclose(f);
  return true;
}

bool parse_commands(const char* path, std::vector<std::uint32_t>& words) {
  std::FILE* f = std::fopen(path, "r");
  if (f == nullptr) return false;
  char line[512];
  bool ok = true;
  while (std::fgets(line, sizeof(line), f) != nullptr) {
    if (line[0] != 'c') {
      ok = false;
      break;
    }
    const char* p = line + 1;
    for (int w = 0; w < aeromanip_fw::kCommandWords; ++w) {
      char* end = nullptr;
      const unsigned long v = std::strtoul(p, &end, 16);
      if (end == p) {
        ok = false;
        break;
      }
      words.push_back(static_cast<std::uint32_t>(v));
      p = end;
    }
    if (!ok) break;
  }
  std::fclose(f);
  return ok;
}

float as_float(std::uint32_t w) {
  float f;
  std::memcpy(&f, &w, sizeof(f));
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && !(argc == 5 && std::string(argv[3]) == "--compare")) {
    std::fprintf(stderr, "usage: firmware_replay_host TRACE OUT.txt [--compare COMMANDS.txt]\n");
    return 2;
  }
  std::vector<unsigned char> trace;
  std::uint32_t n = 0;
  if (!read_file(argv[1], trace) || trace.size() < std::size_t(aeromanip_fw::kTraceHeaderBytes) ||
      !aeromanip_fw::parse_trace_header(trace.data(), n) ||
      trace.size() != std::size_t(aeromanip_fw::kTraceHeaderBytes) +
                          std::size_t(n) * sizeof(aeromanip_fw::FirmwareSample)) {
    std::fprintf(stderr, "firmware_replay_host: %s is not a firmware trace\n", argv[1]);
    return 1;
  }
  if (!aeromanip_fw::firmware_init()) {
    std::fprintf(stderr, "firmware_replay_host: the actor's goldens do not reproduce\n");
    return 1;
  }
  std::FILE* out = std::fopen(argv[2], "w");
  if (out == nullptr) return 1;
  std::vector<std::uint32_t> host;
  char line[512];
  for (std::uint32_t k = 0; k < n; ++k) {
    aeromanip_fw::FirmwareSample s;
    std::memcpy(&s, trace.data() + aeromanip_fw::kTraceHeaderBytes + k * sizeof(s), sizeof(s));
    const aeromanip_fw::FirmwareCommands c = aeromanip_fw::firmware_step(s);
    std::uint32_t words[aeromanip_fw::kCommandWords];
    std::memcpy(words, &c, sizeof(words));
    host.insert(host.end(), words, words + aeromanip_fw::kCommandWords);
    const int len = aeromanip_fw::format_command_line(words, line);
    std::fwrite(line, 1, std::size_t(len), out);
  }
  std::fclose(out);
  std::printf("firmware_replay_host: %s, %u ticks replayed\n", aeromanip_fw::firmware_actor_name(),
              n);
  if (argc != 5) return 0;

  std::vector<std::uint32_t> target;
  if (!parse_commands(argv[4], target) || target.size() != host.size()) {
    std::fprintf(stderr, "firmware_replay_host: %s: expected %u command lines\n", argv[4], n);
    return 1;
  }
  // Groups of FirmwareCommands: [0,4) rotors, [4,7) joints, [7,17) policy, [17,27) flown action.
  const char* names[4] = {"rotor thrust [N]", "joint torque [N m]", "policy action",
                          "flown action"};
  const int begin[5] = {0, 4, 7, 17, 27};
  double max_abs[4] = {0, 0, 0, 0}, max_rel[4] = {0, 0, 0, 0};
  std::uint32_t bit_diffs = 0, status_diffs = 0, failures = 0;
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t* h = host.data() + std::size_t(k) * aeromanip_fw::kCommandWords;
    const std::uint32_t* t = target.data() + std::size_t(k) * aeromanip_fw::kCommandWords;
    if (h[27] != t[27]) ++status_diffs;
    for (int g = 0; g < 4; ++g) {
      for (int i = begin[g]; i < begin[g + 1]; ++i) {
        if (h[i] != t[i]) ++bit_diffs;
        const double hv = as_float(h[i]), tv = as_float(t[i]);
        const double d = std::fabs(hv - tv);
        if (!std::isfinite(tv) || !(d <= kRelTol * (1.0 + std::fabs(hv)))) {
          if (failures++ < 10)
            std::fprintf(stderr, "tick %u %s[%d]: host %.9g target %.9g\n", k, names[g],
                         i - begin[g], hv, tv);
        }
        max_abs[g] = std::max(max_abs[g], d);
        max_rel[g] = std::max(max_rel[g], d / (1.0 + std::fabs(hv)));
      }
    }
  }
  for (int g = 0; g < 4; ++g)
    std::printf("compare: %-20s max |diff| %.3g, max |diff| / (1 + |host|) %.3g\n", names[g],
                max_abs[g], max_rel[g]);
  std::printf("compare: %u of %u values differ in their bits, %u status words differ\n", bit_diffs,
              n * 27u, status_diffs);
  if (failures > 0 || status_diffs > 0) {
    std::fprintf(stderr, "compare: FAILED (%u values outside %.0e * (1 + |host|))\n", failures,
                 kRelTol);
    return 1;
  }
  std::printf("compare: passed (bound %.0e * (1 + |host|))\n", kRelTol);
  return 0;
}
