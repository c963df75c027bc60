#pragma once
// A minimal fork-join loop for the heaviest per-item loops of one request (normals, synthesis,
// collision). No pool: the server's worker pool schedules requests; a request may split its own
// loops over a few short-lived threads when its options ask for it (num_threads > 1).

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace grasp {

/// Calls fn(begin, end, worker) on contiguous chunks of [0, n), one chunk per worker, worker 0
/// on the calling thread. Runs inline when threads <= 1 or n < min_per_thread * 2. `fn` must not
/// throw and must only write to per-item or per-worker state.
template <class Fn>
void ParallelFor(std::size_t n, int threads, Fn&& fn, std::size_t min_per_thread = 64) {
  std::size_t workers = threads > 1 ? static_cast<std::size_t>(threads) : 1;
  workers = std::min(workers, std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_per_thread)));
  if (workers <= 1) {
    fn(std::size_t{0}, n, 0);
    return;
  }
  const std::size_t chunk = (n + workers - 1) / workers;
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w) {
    const std::size_t begin = std::min(n, w * chunk), end = std::min(n, begin + chunk);
    pool.emplace_back([&fn, begin, end, w] { fn(begin, end, static_cast<int>(w)); });
  }
  fn(std::size_t{0}, std::min(n, chunk), 0);
  for (auto& t : pool) t.join();
}

}  // namespace grasp
