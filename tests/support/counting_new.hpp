// SPDX-License-Identifier: Apache-2.0
// Test support: counting global allocation functions, for tests that prove a path allocates
// nothing. Include it in exactly one translation unit of a test program (it replaces the
// process's operator new and delete).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace sslbpinn::testing {
inline std::atomic<bool> g_counting{true};  // off: allocations during set-up are not counted
inline std::atomic<std::size_t> g_allocations{0};
// The same count for the calling thread alone (a loop beside threads that may allocate).
inline thread_local std::size_t t_allocations = 0;
}  // namespace sslbpinn::testing

// They pair malloc with free by construction; GCC cannot see that once it inlines them.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (sslbpinn::testing::g_counting.load(std::memory_order_relaxed)) {
    sslbpinn::testing::g_allocations.fetch_add(1, std::memory_order_relaxed);
    ++sslbpinn::testing::t_allocations;
  }
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (sslbpinn::testing::g_counting.load(std::memory_order_relaxed)) {
    sslbpinn::testing::g_allocations.fetch_add(1, std::memory_order_relaxed);
    ++sslbpinn::testing::t_allocations;
  }
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
