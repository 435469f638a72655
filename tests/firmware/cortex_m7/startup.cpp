// Reset and fault handlers for the Cortex-M7 image (QEMU mps2-an500): vector table, FPU
// enable, .data copy, .bss zero, stack painting (for the high-water mark), C++ static
// constructors, then main(). No C library start files are linked (-nostartfiles).
#include <cstdint>

#include "semihosting.hpp"

extern "C" {
extern std::uint32_t __data_load[], __data_start[], __data_end[], __bss_start[], __bss_end[];
extern std::uint32_t __stack_bottom[], __stack_top[];
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();
void Reset_Handler();
void Fault_Handler();
// No global object of the image is ever destroyed (the firmware never returns): registering a
// destructor is a no-op, so no atexit table (and no heap) is linked.
int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }
void* __dso_handle = nullptr;
}

namespace fw_startup {
/// Pattern painted over the unused stack at reset; the first word that differs from it, counted
/// from the bottom, marks the deepest stack use.
constexpr std::uint32_t kStackPaint = 0xa5a5c3c3u;
}  // namespace fw_startup

/// Bytes of stack that were ever used since reset (the painted words that were overwritten).
extern "C" std::uint32_t fw_stack_high_water_bytes() {
  const std::uint32_t* p = __stack_bottom;
  while (p < __stack_top && *p == fw_startup::kStackPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                    reinterpret_cast<std::uintptr_t>(p));
}
extern "C" std::uint32_t fw_stack_size_bytes() {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                    reinterpret_cast<std::uintptr_t>(__stack_bottom));
}

extern "C" __attribute__((noreturn, used)) void Reset_Handler() {
  // CP10 and CP11 full access (CPACR, Armv7-M ARM B3.2.20) before any floating-point instruction.
  volatile std::uint32_t* const cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  for (std::uint32_t *src = __data_load, *dst = __data_start; dst < __data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = __bss_start; dst < __bss_end;) *dst++ = 0u;
  // Paint the stack below the current frame (with a margin for this function's own frame).
  std::uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (volatile std::uint32_t* p = __stack_bottom; p < sp - 16;) *p++ = fw_startup::kStackPaint;
  for (void (**f)() = __init_array_start; f < __init_array_end; ++f) (*f)();
  semihost::exit(main());
}

extern "C" __attribute__((noreturn, used)) void Fault_Handler() {
  semihost::print("fw: FAULT (HardFault, MemManage, BusFault or UsageFault)\n");
  semihost::exit(1);
}

// Armv7-M vector table: initial SP, then the 15 system exceptions (external interrupts unused).
__attribute__((section(".isr_vector"), used)) void (*const g_vector_table[16])() = {
    reinterpret_cast<void (*)()>(__stack_top),
    Reset_Handler,
    Fault_Handler,  // NMI
    Fault_Handler,  // HardFault
    Fault_Handler,  // MemManage
    Fault_Handler,  // BusFault
    Fault_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Fault_Handler,  // SVCall
    Fault_Handler,  // DebugMonitor
    nullptr,
    Fault_Handler,  // PendSV
    Fault_Handler,  // SysTick (never enabled as an interrupt)
};
