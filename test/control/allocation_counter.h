// Counts heap allocations of the test binary, so a test can prove that a real-time call
// allocates nothing. The malloc family is interposed (glibc: the executable's definitions win
// over libc's for every library, so operator new, std::vector and Eigen's dynamic matrices are
// all seen) and forwards to glibc's own allocator. Include in exactly one file per test binary.
//
// Under AddressSanitizer the sanitizer owns the malloc family (an interposer here would run
// before its initialisation and bypass its checks): the allocations are counted by its
// allocation hook instead, which sees the same calls.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>

#include <malloc.h>

#if defined(__SANITIZE_ADDRESS__)
#define AVATAR_TELEMANIP_ASAN_ALLOCATION_HOOK 1
// The sanitizer runtime's interface (sanitizer/allocator_interface.h, which GCC does not ship).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));
#else
extern "C" {
void* __libc_malloc(std::size_t size) noexcept;
void* __libc_calloc(std::size_t count, std::size_t size) noexcept;
void* __libc_realloc(void* p, std::size_t size) noexcept;
void* __libc_memalign(std::size_t alignment, std::size_t size) noexcept;
}
#endif

namespace avatar_telemanip {
namespace test {
inline std::atomic<long> g_allocations{0};

/// Allocations made while the object lives.
class AllocationCounter {
 public:
  AllocationCounter() : start_(g_allocations.load()) {}
  long count() const { return g_allocations.load() - start_; }

 private:
  long start_;
};
#if defined(AVATAR_TELEMANIP_ASAN_ALLOCATION_HOOK)
inline void countAllocation(const volatile void*, std::size_t) {
  ++g_allocations;
}
inline void ignoreFree(const volatile void*) {}
/// Installs the hook at static initialisation, before any test runs.
struct AllocationHook {
  AllocationHook() { __sanitizer_install_malloc_and_free_hooks(&countAllocation, &ignoreFree); }
};
inline AllocationHook g_allocation_hook;
#endif
}  // namespace test
}  // namespace avatar_telemanip

#if !defined(AVATAR_TELEMANIP_ASAN_ALLOCATION_HOOK)
extern "C" {
void* malloc(std::size_t size) noexcept {
  ++avatar_telemanip::test::g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  ++avatar_telemanip::test::g_allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  ++avatar_telemanip::test::g_allocations;
  return __libc_realloc(p, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  ++avatar_telemanip::test::g_allocations;
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : 12;  // ENOMEM
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  ++avatar_telemanip::test::g_allocations;
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  ++avatar_telemanip::test::g_allocations;
  return __libc_memalign(alignment, size);
}
}
#endif
