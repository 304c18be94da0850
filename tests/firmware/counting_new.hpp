// Test support: a counting global operator new, for tests that prove a path allocates nothing.
// Include it in exactly one translation unit of a test program.
#pragma once

// The replaced operator new/delete below are a malloc/free pair; GCC cannot see that through inlining.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#include <atomic>
#include <cstdlib>
#include <new>

namespace sslbpinn::testing {
inline std::atomic<long> g_news{0};
}  // namespace sslbpinn::testing

// The real-time tick must never get here.
void* operator new(std::size_t n) {
  sslbpinn::testing::g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
