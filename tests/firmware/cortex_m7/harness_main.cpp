// Test harness of the Cortex-M7 image: replays a recorded trace through firmware_step() and
// writes the commands (hexadecimal bit patterns, trace_format.hpp) to a host file, all through
// semihosting; then reports the instruction counts and the stack high-water mark.
//   qemu-system-arm -M mps2-an500 -nographic -icount shift=0 -kernel IMAGE
//     -semihosting-config enable=on,target=native,arg=IMAGE,arg=TRACE,arg=COMMANDS_OUT
// Instruction counts: under -icount shift=0 QEMU's virtual clock advances 1 ns per executed
// instruction, and SysTick (clocked from the board's 25 MHz system clock) counts that virtual
// time; the harness calibrates the instructions per SysTick count with a loop of known length.
#include <cstdint>
#include <cstring>

#include "../firmware_step.hpp"
#include "../trace_format.hpp"
#include "semihosting.hpp"

extern "C" std::uint32_t fw_stack_high_water_bytes();
extern "C" std::uint32_t fw_stack_size_bytes();

namespace {

volatile std::uint32_t* const kSystCsr = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t* const kSystRvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t* const kSystCvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);

void systick_start() {
  *kSystRvr = 0x00FFFFFFu;
  *kSystCvr = 0u;
  *kSystCsr = 0x5u;  // ENABLE | CLKSOURCE = processor clock, no interrupt
}
// SysTick counts down; elapsed counts between two reads (less than one 2^24 wrap).
inline std::uint32_t systick_now() { return *kSystCvr; }
inline std::uint32_t elapsed(std::uint32_t t0, std::uint32_t t1) { return (t0 - t1) & 0x00FFFFFFu; }

char g_line[512];

void print_u32(const char* label, std::uint32_t v) {
  char digits[11];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10u);
    v /= 10u;
  } while (v != 0u);
  int k = 0;
  for (const char* p = label; *p != '\0';) g_line[k++] = *p++;
  while (n > 0) g_line[k++] = digits[--n];
  g_line[k++] = '\n';
  g_line[k] = '\0';
  semihost::print(g_line);
}

// Splits the semihosting command line "IMAGE TRACE OUT" in place.
bool split_args(char* cmd, char** args, int n_args) {
  int found = 0;
  char* p = cmd;
  while (*p != '\0' && found < n_args) {
    while (*p == ' ') *p++ = '\0';
    if (*p == '\0') break;
    args[found++] = p;
    while (*p != '\0' && *p != ' ') ++p;
  }
  while (*p == ' ') *p++ = '\0';
  return found == n_args;
}

struct TickStats {
  std::uint32_t count = 0;
  std::uint64_t sum = 0;
  std::uint32_t max = 0;
  void add(std::uint32_t v) {
    ++count;
    sum += v;
    if (v > max) max = v;
  }
};

}  // namespace

int main() {
  char cmd[384];
  char* args[3];
  if (!semihost::cmdline(cmd, sizeof(cmd)) || !split_args(cmd, args, 3)) {
    semihost::print("fw: usage: IMAGE TRACE COMMANDS_OUT (semihosting arguments)\n");
    return 1;
  }
  const std::int32_t in = semihost::open(args[1], 1);
  const std::int32_t out = semihost::open(args[2], 5);
  if (in < 0 || out < 0) {
    semihost::print("fw: cannot open the trace or the output file\n");
    return 1;
  }
  unsigned char header[aeromanip_fw::kTraceHeaderBytes];
  std::uint32_t n_samples = 0;
  if (semihost::read(in, header, sizeof(header)) != 0 ||
      !aeromanip_fw::parse_trace_header(header, n_samples)) {
    semihost::print("fw: not a firmware trace\n");
    return 1;
  }
  semihost::print("fw: actor ");
  semihost::print(aeromanip_fw::firmware_actor_name());
  semihost::print("\n");
  const bool init_ok = aeromanip_fw::firmware_init();
  print_u32("fw: actor goldens reproduced ", init_ok ? 1u : 0u);

  systick_start();
  // Calibration: this loop executes exactly 2 instructions per iteration (subs, bne).
  constexpr std::uint32_t kCalibIterations = 1000000u;
  std::uint32_t n_loop = kCalibIterations;
  const std::uint32_t c0 = systick_now();
  __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n_loop) : : "cc");
  const std::uint32_t calib_counts = elapsed(c0, systick_now());
  print_u32("fw: calibration loop instructions ", 2u * kCalibIterations);
  print_u32("fw: calibration loop systick counts ", calib_counts);

  TickStats policy_ticks, inner_ticks;
  std::uint32_t n_done = 0;
  for (; n_done < n_samples; ++n_done) {
    aeromanip_fw::FirmwareSample s;
    if (semihost::read(in, &s, sizeof(s)) != 0) break;
    const std::uint32_t t0 = systick_now();
    const aeromanip_fw::FirmwareCommands c = aeromanip_fw::firmware_step(s);
    const std::uint32_t dt = elapsed(t0, systick_now());
    ((c.status & aeromanip_fw::kStatusPolicyTick) != 0u ? policy_ticks : inner_ticks).add(dt);
    std::uint32_t words[aeromanip_fw::kCommandWords];
    std::memcpy(words, &c, sizeof(words));
    const int len = aeromanip_fw::format_command_line(words, g_line);
    if (semihost::write(out, g_line, static_cast<std::uint32_t>(len)) != 0) break;
  }
  semihost::close(in);
  semihost::close(out);
  print_u32("fw: ticks replayed ", n_done);

  // The 100 Hz part alone, on the last sample of the trace (after the replay, so it does not
  // disturb the recorded commands).
  TickStats policy_only;
  {
    aeromanip_fw::FirmwareSample s{};
    s.q_WB[0] = 1.0f;
    s.goal_p_WG_m[2] = 1.0f;
    float a[10];
    for (int k = 0; k < 8; ++k) {
      const std::uint32_t t0 = systick_now();
      aeromanip_fw::firmware_policy_only(s, a);
      policy_only.add(elapsed(t0, systick_now()));
      s.theta_rad[0] += 0.01f;
    }
  }
  // SysTick counts are reported raw; instructions = counts * calibration instructions / counts.
  print_u32("fw: policy ticks ", policy_ticks.count);
  print_u32("fw: policy tick systick counts sum ", static_cast<std::uint32_t>(policy_ticks.sum));
  print_u32("fw: policy tick systick counts max ", policy_ticks.max);
  print_u32("fw: inner ticks ", inner_ticks.count);
  print_u32("fw: inner tick systick counts sum ", static_cast<std::uint32_t>(inner_ticks.sum));
  print_u32("fw: inner tick systick counts max ", inner_ticks.max);
  print_u32("fw: policy only calls ", policy_only.count);
  print_u32("fw: policy only systick counts sum ", static_cast<std::uint32_t>(policy_only.sum));
  print_u32("fw: stack size bytes ", fw_stack_size_bytes());
  print_u32("fw: stack high water bytes ", fw_stack_high_water_bytes());
  return (init_ok && n_done == n_samples) ? 0 : 1;
}
