// Counts the malloc family: by interposing it over glibc's implementation, or,
// in a sanitizer build (whose runtime owns malloc, so interposing would mix
// two allocators), through the sanitizer's own allocation hook.
#include "util/alloc_counter.h"

#include <atomic>
#include <cerrno>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define HYDRA_SANITIZER_MALLOC 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HYDRA_SANITIZER_MALLOC 1
#endif

namespace {
std::atomic<bool> counting{false};
std::atomic<size_t> count{0};
void Note() {
  if (counting.load(std::memory_order_relaxed)) count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#ifdef HYDRA_SANITIZER_MALLOC

// sanitizer/allocator_interface.h, which GCC does not ship.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void OnMalloc(const volatile void*, size_t) { Note(); }
void OnFree(const volatile void*) {}
const int installed = __sanitizer_install_malloc_and_free_hooks(OnMalloc, OnFree);
}  // namespace

#else

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);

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

#endif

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
