// Statistics the benchmark programs print.
#ifndef GALLOP_TESTS_BENCH_BENCH_STATS_H_
#define GALLOP_TESTS_BENCH_BENCH_STATS_H_

#include <algorithm>
#include <cstddef>
#include <vector>

namespace gallop::bench {

// The q-quantile (q in [0, 1]) of `values` (non-empty) by the nearest rank: q = 0.5 the
// median, 1 the maximum.
inline double Percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const size_t i = std::min(values.size() - 1, static_cast<size_t>(q * (values.size() - 1) + 0.5));
  return values[i];
}

}  // namespace gallop::bench

#endif  // GALLOP_TESTS_BENCH_BENCH_STATS_H_
