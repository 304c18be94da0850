// SPDX-License-Identifier: Apache-2.0
// The thread pool of sslbpinn-sim's runs and of a study's: indices 0..count-1 handed out in order,
// one at a time, to `threads` workers.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <optional>

namespace sslbpinn::simapp {

struct PoolFailure {
  std::size_t index = 0;  // the job that threw first
  std::exception_ptr error;
};

// Runs job(i) for every i; once a job throws no new job starts, and the first exception is
// returned (the jobs already running finish). Results belong in per-index slots or behind the
// caller's own lock: the order in which jobs finish depends on timing.
[[nodiscard]] std::optional<PoolFailure> run_pool(std::size_t count, unsigned threads,
                                                  const std::function<void(std::size_t)>& job);

}  // namespace sslbpinn::simapp
