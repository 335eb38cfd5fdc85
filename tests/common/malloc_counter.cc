// Malloc-level heap counter (see malloc_counter.h). Its own translation unit: the compiler
// must not see these definitions next to the calls it checks (it would pair or elide them).
#include "tests/common/malloc_counter.h"

#include <malloc.h>
#include <stdlib.h>
#include <string.h>

#include <atomic>
#include <cstddef>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_allocs{0};
std::atomic<long> g_frees{0};
std::atomic<long> g_probe{0};  // every allocation, armed or not (MallocIsInterposed)
std::atomic<bool> g_abort{false};  // LVI_ALLOC_ABORT=1: abort() at the first armed allocation
void* volatile g_sink = nullptr;

inline void CountAlloc() {
  g_probe.fetch_add(1, std::memory_order_relaxed);
  if (g_armed.load(std::memory_order_relaxed)) {
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    if (g_abort.load(std::memory_order_relaxed)) abort();  // the allocating call is on the stack
  }
}
}  // namespace

namespace lvi::test {
void ArmAllocCounter(bool on) {
  if (on) {
    g_allocs = 0;
    g_frees = 0;
    const char* a = getenv("LVI_ALLOC_ABORT");  // read before arming: getenv does not allocate
    g_abort = a != nullptr && a[0] == '1';
  }
  g_armed = on;
}
long AllocCount() { return g_allocs.load(); }
long FreeCount() { return g_frees.load(); }
bool MallocIsInterposed() {
  // strdup allocates inside glibc (another object file, through its PLT): it reaches the
  // counter only if the interposition works for code that is not ours.
  const long before = g_probe.load();
  char* s = strdup("probe");
  g_sink = s;
  free(s);
  return g_probe.load() > before;
}
}  // namespace lvi::test

extern "C" {
void* malloc(std::size_t n) noexcept {
  CountAlloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) noexcept {
  CountAlloc();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) noexcept {
  CountAlloc();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) noexcept {
  CountAlloc();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) noexcept {
  CountAlloc();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) noexcept {
  CountAlloc();
  void* r = __libc_memalign(a, n);
  if (r == nullptr) return 12;  // ENOMEM
  *p = r;
  return 0;
}
void* valloc(std::size_t n) noexcept {
  CountAlloc();
  return __libc_valloc(n);
}
void* pvalloc(std::size_t n) noexcept {
  CountAlloc();
  return __libc_pvalloc(n);
}
void free(void* p) noexcept {
  if (p != nullptr && g_armed.load(std::memory_order_relaxed)) {
    g_frees.fetch_add(1, std::memory_order_relaxed);
  }
  __libc_free(p);
}
}

// Every global operator new ends in the counted malloc / aligned_alloc above.
namespace {
void* NewImpl(std::size_t n) {
  if (void* p = malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* NewAlignedImpl(std::size_t n, std::align_val_t a) {
  void* p = nullptr;
  const std::size_t al = static_cast<std::size_t>(a) < sizeof(void*) ? sizeof(void*)
                                                                     : static_cast<std::size_t>(a);
  if (posix_memalign(&p, al, n == 0 ? 1 : n) != 0) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return NewImpl(n); }
void* operator new[](std::size_t n) { return NewImpl(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return NewImpl(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return NewImpl(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) { return NewAlignedImpl(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return NewAlignedImpl(n, a); }
void operator delete(void* p) noexcept { free(p); }
void operator delete[](void* p) noexcept { free(p); }
void operator delete(void* p, std::size_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t) noexcept { free(p); }
void operator delete(void* p, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { free(p); }
