// Interposes the malloc family over glibc's implementation.
#include "alloc_counter.h"

#include <atomic>
#include <cerrno>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
}

namespace {
std::atomic<bool> counting{false};
std::atomic<size_t> count{0};
void Note() {
  if (counting.load(std::memory_order_relaxed)) count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  Note();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  Note();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  Note();
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  Note();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  Note();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  Note();
  void* p = __libc_memalign(a, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}

namespace hydra::testing {

void StartCountingAllocations() {
  count = 0;
  counting = true;
}

size_t StopCountingAllocations() {
  counting = false;
  return count.load();
}

}  // namespace hydra::testing
