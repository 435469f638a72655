// Counting allocator for the tests: interposes the C allocation functions of glibc, which every
// heap allocation goes through (operator new, std containers, Eigen's aligned_malloc). Under
// AddressSanitizer the sanitizer owns malloc, so counting is disabled there and
// allocation_counting_enabled() says so.
#include "support/alloc_counter.hpp"

#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define AEROMANIP_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define AEROMANIP_TEST_ASAN 1
#endif
#endif

namespace {
thread_local std::uint64_t g_allocations = 0;
}

namespace aeromanip_test {
std::uint64_t allocation_count() noexcept { return g_allocations; }
#ifdef AEROMANIP_TEST_ASAN
bool allocation_counting_enabled() noexcept { return false; }
#else
bool allocation_counting_enabled() noexcept { return true; }
#endif
}  // namespace aeromanip_test

#ifndef AEROMANIP_TEST_ASAN
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) {
  ++g_allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  ++g_allocations;
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  ++g_allocations;
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) {
  ++g_allocations;
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  ++g_allocations;
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  ++g_allocations;
  void* p = __libc_memalign(a, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif
