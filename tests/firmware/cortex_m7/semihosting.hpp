#pragma once
// ARM semihosting (the "Semihosting for AArch32 and AArch64" specification): on M-profile a
// `bkpt 0xAB` with the operation in r0 and a parameter block address in r1; QEMU services it
// when started with -semihosting-config enable=on. Used by the test harness only, never by the
// control code.
#include <cstdint>

namespace semihost {

enum Op : std::uint32_t {
  kOpen = 0x01,
  kClose = 0x02,
  kWrite0 = 0x04,
  kWrite = 0x05,
  kRead = 0x06,
  kGetCmdline = 0x15,
  kExit = 0x18,
};

inline std::int32_t call(std::uint32_t op, const void* arg) noexcept {
  register std::uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return static_cast<std::int32_t>(r0);
}

inline std::uint32_t length(const char* s) noexcept {
  std::uint32_t n = 0;
  while (s[n] != '\0') ++n;
  return n;
}

/// Mode 1 = "rb", 5 = "wb" (the specification's fopen mode table). Returns -1 on failure.
inline std::int32_t open(const char* path, std::uint32_t mode) noexcept {
  const std::uint32_t block[3] = {reinterpret_cast<std::uint32_t>(path), mode, length(path)};
  return call(kOpen, block);
}
inline void close(std::int32_t fd) noexcept {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(fd)};
  call(kClose, block);
}
/// Returns the number of bytes NOT read (0 = all read).
inline std::int32_t read(std::int32_t fd, void* buf, std::uint32_t n) noexcept {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(fd),
                                  reinterpret_cast<std::uint32_t>(buf), n};
  return call(kRead, block);
}
/// Returns the number of bytes NOT written (0 = all written).
inline std::int32_t write(std::int32_t fd, const void* buf, std::uint32_t n) noexcept {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(fd),
                                  reinterpret_cast<std::uint32_t>(buf), n};
  return call(kWrite, block);
}
inline void print(const char* s) noexcept { call(kWrite0, s); }
/// The command line QEMU was given (-semihosting-config ...,arg=A,arg=B -> "A B").
inline bool cmdline(char* buf, std::uint32_t size) noexcept {
  std::uint32_t block[2] = {reinterpret_cast<std::uint32_t>(buf), size};
  return call(kGetCmdline, block) == 0;
}
/// Ends the QEMU process: status 0 for ADP_Stopped_ApplicationExit, 1 otherwise.
[[noreturn]] inline void exit(int status) noexcept {
  const std::uint32_t reason = status == 0 ? 0x20026u : 0x20023u;  // ApplicationExit, RunTimeError
  call(kExit, reinterpret_cast<const void*>(reason));
  for (;;) {
  }
}

}  // namespace semihost
