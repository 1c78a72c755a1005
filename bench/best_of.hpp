#pragma once
// The best wall-clock time (s) of n runs of f, for the benchmark programs.
#include <algorithm>
#include <chrono>

namespace calmride::bench {

template <class F>
double best_of(int n, F f) {
  double best = 1e300;
  for (int i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

}  // namespace calmride::bench
