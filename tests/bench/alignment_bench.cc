// The service's query scan: SmithWatermanScore of one key-frame label sequence (K = 8 labels,
// length 20) against 100 000 stored sequences of 5-60 labels (normal around 20, fixed seed),
// on 1 and 2 threads (OpenMP). Reports DP cells and sequences per second of wall time, and
// cells per second of worker CPU time; the traceback aligner on one 20 x 20 pair is measured
// beside it. BM_HistogramAffinityScan: the fused method's second score, HistogramMatcher of one
// query's strain histograms (40 frames x 16 bins) against 2000 candidates of 30-60 frames (random
// shares, fixed seed), one thread, without early stops (the worst case).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <random>
#include <vector>

#include "core/alignment.h"
#include "core/strain_histograms.h"

namespace gallop {
namespace {

constexpr int kLabels = 8;
constexpr int kStored = 100000;
constexpr int kQueryLength = 20;

// The thesis' scoring from K random cluster centres: affinity mean(D) - D_kl, gap mean(D) / 6.
ScoringScheme MakeScoring(std::mt19937& rng) {
  std::uniform_real_distribution<double> coord(-1.0, 1.0);
  Eigen::MatrixXd centres(kLabels, 4);
  for (int r = 0; r < kLabels; ++r) {
    for (int c = 0; c < 4; ++c) centres(r, c) = coord(rng);
  }
  Eigen::MatrixXd d(kLabels, kLabels);
  for (int r = 0; r < kLabels; ++r) {
    for (int c = 0; c < kLabels; ++c) d(r, c) = (centres.row(r) - centres.row(c)).norm();
  }
  ScoringScheme s;
  s.substitution = Eigen::MatrixXd::Constant(kLabels, kLabels, d.mean()) - d;
  s.gap = d.mean() / 6;
  return s;
}

// Stored sequences back to back in one array, as a column store would hold them.
struct Corpus {
  ScoringScheme scoring;
  std::vector<int> query;
  std::vector<int> labels;
  std::vector<int64_t> offsets;  // sequence s is labels[offsets[s], offsets[s + 1])
  int64_t cells = 0;             // sum over s of |query| * |s|
};

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

const Corpus& GetCorpus() {
  static const Corpus* corpus = [] {
    auto* c = new Corpus;
    std::mt19937 rng(20240601);
    c->scoring = MakeScoring(rng);
    std::uniform_int_distribution<int> label(0, kLabels - 1);
    std::normal_distribution<double> length(20, 8);
    c->query.resize(kQueryLength);
    for (int& l : c->query) l = label(rng);
    c->offsets.reserve(kStored + 1);
    c->offsets.push_back(0);
    for (int s = 0; s < kStored; ++s) {
      const int n = std::clamp(static_cast<int>(std::lround(length(rng))), 5, 60);
      for (int i = 0; i < n; ++i) c->labels.push_back(label(rng));
      c->offsets.push_back(static_cast<int64_t>(c->labels.size()));
      c->cells += static_cast<int64_t>(kQueryLength) * n;
    }
    return c;
  }();
  return *corpus;
}

void BM_SmithWatermanScan(benchmark::State& state) {
  const Corpus& c = GetCorpus();
  const int threads = static_cast<int>(state.range(0));
  std::vector<double> scores(kStored);
  const absl::Span<const int> query(c.query);
  double thread_cpu_seconds = 0;
  for (auto _ : state) {
#pragma omp parallel num_threads(threads) reduction(+ : thread_cpu_seconds)
    {
      const double start = ThreadCpuSeconds();
#pragma omp for schedule(static)
      for (int s = 0; s < kStored; ++s) {
        const absl::Span<const int> stored(c.labels.data() + c.offsets[s],
                                           c.offsets[s + 1] - c.offsets[s]);
        scores[s] = SmithWatermanScore(query, stored, c.scoring);
      }
      thread_cpu_seconds += ThreadCpuSeconds() - start;
    }
    benchmark::DoNotOptimize(scores.data());
    benchmark::ClobberMemory();
  }
  // Cells per second of CPU time summed over the worker threads: the per-core speed, which
  // stays meaningful when the machine is shared and wall time is not.
  state.counters["cells_per_cpu_s"] =
      static_cast<double>(c.cells) * static_cast<double>(state.iterations()) / thread_cpu_seconds;
  state.counters["cells_per_s"] = benchmark::Counter(static_cast<double>(c.cells),
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.counters["seqs_per_s"] =
      benchmark::Counter(kStored, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["mean_len"] = static_cast<double>(c.labels.size()) / kStored;
}
BENCHMARK(BM_SmithWatermanScan)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_AlignSmithWatermanPair(benchmark::State& state) {
  const Corpus& c = GetCorpus();
  const absl::Span<const int> query(c.query);
  const absl::Span<const int> stored(c.labels.data(), kQueryLength);
  for (auto _ : state) {
    LocalAlignment al = AlignSmithWaterman(query, stored, c.scoring);
    benchmark::DoNotOptimize(al);
  }
  state.counters["cells_per_s"] = benchmark::Counter(kQueryLength * kQueryLength,
                                                     benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_AlignSmithWatermanPair);

Eigen::MatrixXd RandomShares(int rows, int bins, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::MatrixXd h(rows, bins);
  for (int r = 0; r < rows; ++r) {
    for (int b = 0; b < bins; ++b) h(r, b) = u(rng);
    h.row(r) /= h.row(r).sum();
  }
  return h;
}

void BM_HistogramAffinityScan(benchmark::State& state) {
  std::mt19937 rng(7);
  const Eigen::MatrixXd query = RandomShares(40, 16, rng);
  std::uniform_int_distribution<int> rows(30, 60);
  std::vector<Eigen::MatrixXd> candidates;
  int64_t cells = 0;
  for (int c = 0; c < 2000; ++c) {
    candidates.push_back(RandomShares(rows(rng), 16, rng));
    cells += query.rows() * candidates.back().rows();
  }
  HistogramMatcher matcher(query);
  for (auto _ : state) {
    double sum = 0;
    for (const Eigen::MatrixXd& c : candidates) sum += *matcher.Affinity(c);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["cells_per_s"] =
      benchmark::Counter(static_cast<double>(cells), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["candidates_per_s"] =
      benchmark::Counter(2000, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_HistogramAffinityScan)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gallop

BENCHMARK_MAIN();
