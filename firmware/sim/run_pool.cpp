// SPDX-License-Identifier: Apache-2.0
#include "run_pool.hpp"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

namespace sslbpinn::simapp {

std::optional<PoolFailure> run_pool(std::size_t count, unsigned threads, const std::function<void(std::size_t)>& job) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mu;
  std::optional<PoolFailure> failure;
  const auto worker = [&] {
    while (!failed) {
      const std::size_t i = next.fetch_add(1);
      if (i >= count) return;
      try {
        job(i);
      } catch (...) {
        std::lock_guard lock(mu);
        if (!failure) failure = PoolFailure{i, std::current_exception()};
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  const std::size_t n = std::clamp<std::size_t>(count, 1, std::max(1u, threads));
  for (std::size_t t = 0; t < n; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  return failure;
}

}  // namespace sslbpinn::simapp
