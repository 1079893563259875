#include "kernels/blas_threads.h"

#include <dlfcn.h>

namespace motif {
namespace {

struct OpenBlas {
  void (*set_threads)(int) = nullptr;
  int (*get_threads)() = nullptr;
  int (*get_parallel)() = nullptr;  // 0 sequential, 1 pthreads, 2 OpenMP
};

const OpenBlas& openblas() {
  static const OpenBlas lib = [] {
    OpenBlas l;
    l.set_threads = reinterpret_cast<void (*)(int)>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    l.get_threads = reinterpret_cast<int (*)()>(::dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    l.get_parallel = reinterpret_cast<int (*)()>(::dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
    if (l.set_threads == nullptr || l.get_threads == nullptr) l = {};
    return l;
  }();
  return lib;
}

struct OpenMp {
  void (*set_threads)(int) = nullptr;
  int (*get_threads)() = nullptr;
};

const OpenMp& openmp() {
  static const OpenMp lib = [] {
    OpenMp l;
    l.set_threads = reinterpret_cast<void (*)(int)>(::dlsym(RTLD_DEFAULT, "omp_set_num_threads"));
    l.get_threads = reinterpret_cast<int (*)()>(::dlsym(RTLD_DEFAULT, "omp_get_max_threads"));
    if (l.set_threads == nullptr || l.get_threads == nullptr) l = {};
    return l;
  }();
  return lib;
}

}  // namespace

ThreadCountScope::ThreadCountScope(int (*get)(), void (*set)(int), int threads) {
  if (get == nullptr || set == nullptr || threads <= 0) return;
  const int current = get();
  if (current == threads) return;
  set(threads);
  set_ = set;
  previous_ = current;
}

ThreadCountScope::~ThreadCountScope() {
  if (previous_ > 0) set_(previous_);
}

OpenMpThreads::OpenMpThreads(int threads) : ThreadCountScope(openmp().get_threads, openmp().set_threads, threads) {}

BlasThreads::BlasThreads(int threads) : ThreadCountScope(openblas().get_threads, openblas().set_threads, threads) {}

OpenBlasThreading openblas_threading() {
  const auto& lib = openblas();
  if (lib.set_threads == nullptr) return OpenBlasThreading::absent;
  switch (lib.get_parallel != nullptr ? lib.get_parallel() : 1) {
    case 0: return OpenBlasThreading::sequential;
    case 2: return OpenBlasThreading::openmp;
    default: return OpenBlasThreading::pthreads;
  }
}

void set_openblas_threads(int threads) {
  if (openblas().set_threads != nullptr) openblas().set_threads(threads);
}

int openblas_threads() { return openblas().get_threads != nullptr ? openblas().get_threads() : 0; }

int openmp_threads() { return openmp().get_threads != nullptr ? openmp().get_threads() : 0; }

}  // namespace motif
