// Malloc-level allocation counter (alloc_count.h). Its own translation unit, so that the compiler
// never sees these definitions next to the calls they count.
#include "alloc_count.h"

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
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_on{false};
std::atomic<long> g_count{0};
std::atomic<long> g_all{0};
void Note() {
  g_all.fetch_add(1, std::memory_order_relaxed);
  if (g_on.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

namespace example {
void ArmAllocCounter(bool on) {
  if (on) g_count = 0;
  g_on = on;
}
long AllocCount() { return g_count.load(); }
bool MallocIsInterposed() {
  const long before = g_all.load();
  char* volatile s = strdup("probe");
  free(s);
  return g_all.load() > before;
}
}  // namespace example

extern "C" {
void* malloc(std::size_t n) noexcept { Note(); return __libc_malloc(n); }
void* calloc(std::size_t a, std::size_t b) noexcept { Note(); return __libc_calloc(a, b); }
void* realloc(void* p, std::size_t n) noexcept { Note(); return __libc_realloc(p, n); }
void* memalign(std::size_t a, std::size_t n) noexcept { Note(); return __libc_memalign(a, n); }
void* aligned_alloc(std::size_t a, std::size_t n) noexcept { Note(); return __libc_memalign(a, n); }
int posix_memalign(void** p, std::size_t a, std::size_t n) noexcept {
  Note();
  void* r = __libc_memalign(a, n);
  if (r == nullptr) return 12;  // ENOMEM
  *p = r;
  return 0;
}
void free(void* p) noexcept { __libc_free(p); }
}

namespace {
void* New(std::size_t n, std::size_t align) {
  void* p = nullptr;
  if (align <= alignof(std::max_align_t)) {
    p = malloc(n == 0 ? 1 : n);
  } else if (posix_memalign(&p, align, n == 0 ? 1 : n) != 0) {
    p = nullptr;
  }
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return New(n, 0); }
void* operator new[](std::size_t n) { return New(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return New(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return New(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return malloc(n == 0 ? 1 : n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return malloc(n == 0 ? 1 : n); }
void operator delete(void* p) noexcept { free(p); }
void operator delete[](void* p) noexcept { free(p); }
void operator delete(void* p, std::size_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t) noexcept { free(p); }
void operator delete(void* p, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { free(p); }
