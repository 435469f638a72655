#pragma once
// The OpenBLAS a training app runs on, looked up at run time (the apps link whichever
// libopenblas.so.0 Debian's alternatives select): its build configuration and threading model.
// Debian ships an OpenMP build (libopenblas0-openmp) and a pthreads build (libopenblas0-pthread,
// pulled in by libopenblas-dev with the higher alternatives priority). In the pthreads build the
// BLAS keeps threads of its own that spin between calls beside the rollout's threads and
// libgomp's; measured on 2 cores: the whole rollout step 20-30 % slower and libtorch's update
// slower too (docs/learning.md, "Speed"). The apps say so when they find it.
#include <dlfcn.h>

#include <cstdio>
#include <string>

namespace aeromanip_apps {

/// What the process's OpenBLAS reports (found = false without OpenBLAS in the process).
struct BlasRuntime {
  bool found = false;
  std::string config;  ///< openblas_get_config(), e.g. "OpenBLAS 0.3.21 ... USE_OPENMP ..."
  std::string core;    ///< openblas_get_corename(): the kernel set in use
  int parallel = -1;   ///< openblas_get_parallel(): 0 sequential, 1 pthreads, 2 OpenMP
};

/// Looks the process's OpenBLAS up; with threads > 0 also sets its thread count.
inline BlasRuntime blas_runtime(int threads = 0) {
  using SetThreadsFn = void (*)(int);
  using GetStringFn = char* (*)();
  using GetIntFn = int (*)();
  BlasRuntime b;
  void* self = dlopen(nullptr, RTLD_NOW);
  if (self == nullptr) return b;
  const auto cfg = reinterpret_cast<GetStringFn>(dlsym(self, "openblas_get_config"));
  if (cfg == nullptr) return b;
  b.found = true;
  b.config = cfg();
  if (const auto core = reinterpret_cast<GetStringFn>(dlsym(self, "openblas_get_corename")))
    b.core = core();
  if (const auto par = reinterpret_cast<GetIntFn>(dlsym(self, "openblas_get_parallel")))
    b.parallel = par();
  if (threads > 0) {
    if (const auto set = reinterpret_cast<SetThreadsFn>(dlsym(self, "openblas_set_num_threads")))
      set(threads);
  }
  return b;
}

/// One line on stderr when the process runs OpenBLAS's pthreads build.
inline void warn_pthreads_blas(const BlasRuntime& b, const char* app) {
  if (!b.found || b.parallel != 1) return;
  std::fprintf(stderr,
               "%s: OpenBLAS is its pthreads build, whose threads spin beside the rollout's "
               "(slower here); select the OpenMP build: update-alternatives --set "
               "libopenblas.so.0-x86_64-linux-gnu "
               "/usr/lib/x86_64-linux-gnu/openblas-openmp/libopenblas.so.0\n",
               app);
}

}  // namespace aeromanip_apps
