#pragma once
// Independent items of a batch on a few threads: each calls `work(i)` for the next unclaimed
// index until none is left. The calling thread works too. `work` must not throw (a batch records
// each item's failure itself).

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace pebbledem {

template <class Work>
void ParallelForEach(std::size_t count, int threads, Work&& work) {
  std::atomic<std::size_t> next{0};
  auto run = [&] {
    for (std::size_t i = next++; i < count; i = next++) work(i);
  };
  const int n = std::max(1, std::min(threads, static_cast<int>(count)));
  std::vector<std::jthread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(run);
  run();
}

}  // namespace pebbledem
