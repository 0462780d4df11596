// A small work-sharing loop for the fit's independent items (sweeps, starts, profile walks).
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace rubid {

// Runs fn(i) for i in [0, n) in up to `threads` threads, handing out one index at a time (the
// items, sweeps or points, differ in cost). Each fn(i) must touch only its own outputs.
template <typename Fn>
void ParallelFor(int n, int threads, const Fn& fn) {
  std::atomic<int> next{0};
  auto work = [&]() {
    for (int i; (i = next++) < n;) fn(i);
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < std::min(threads, n); ++w) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

}  // namespace rubid
