// The service's query scan: SmithWatermanScore of one key-frame label sequence (K = 8 labels,
// length 20) against 100 000 stored sequences of 5-60 labels (normal around 20, fixed seed),
// on 1 and 2 threads (OpenMP). Reports DP cells and sequences per second of wall time, and
// cells per second of worker CPU time; the traceback aligner on one 20 x 20 pair is measured
// beside it. BM_HistogramAffinityScan: the fused method's second score, HistogramMatcher of one
// query's strain histograms (40 frames x 16 bins) against 2000 candidates of 30-60 frames (random
// shares, fixed seed), one thread, without early stops (the worst case).
// BM_BoundScan: the same scan as the integer SIMD upper bound of the exact cascade
// (core/similarity/alignment_bound.h) on the SSE4.1 and the AVX2 kernel; BM_ParasailScan:
// parasail's 16-bit Smith-Waterman kernels (one query profile reused, linear gap as open = extend)
// on the same sequences with the same quantised integer scores, built only when parasail is
// installed; its counter `mismatches` counts the first 1000 sequences whose parasail score differs
// from the bound scan's integer score (which equals parasail's unvectorised parasail_sw on them).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <random>
#include <vector>

#include "core/analysis/strain_histograms.h"
#include "core/similarity/alignment.h"
#include "core/similarity/alignment_bound.h"
#include "tests/scoring_support.h"

#ifdef GALLOP_HAVE_PARASAIL
#include <parasail.h>

#include <string>
#endif

namespace gallop {
namespace {

constexpr int kLabels = 8;
constexpr int kStored = 100000;
constexpr int kQueryLength = 20;

// Stored sequences back to back in one array, as a column store would hold them.
struct Corpus {
  ScoringScheme scoring;
  std::vector<int> query;
  std::vector<int> labels;
  std::vector<uint8_t> bytes;                    // labels as the index stores them
  std::vector<absl::Span<const uint8_t>> spans;  // sequence s within bytes
  std::vector<int64_t> offsets;                  // sequence s is labels[offsets[s], offsets[s + 1])
  int64_t cells = 0;                             // sum over s of |query| * |s|
};

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Runs body(thread) on `threads` OpenMP threads (the body may hold an orphaned `omp for`);
// returns their summed CPU seconds.
template <typename Body>
double OnThreads(int threads, const Body& body) {
  double cpu_seconds = 0;
#pragma omp parallel num_threads(threads) reduction(+ : cpu_seconds)
  {
    const double start = ThreadCpuSeconds();
    body(omp_get_thread_num());
    cpu_seconds += ThreadCpuSeconds() - start;
  }
  return cpu_seconds;
}

const Corpus& GetCorpus() {
  static const Corpus* corpus = [] {
    auto* c = new Corpus;
    std::mt19937 rng(20240601);
    c->scoring = ClusterScoring(kLabels, rng, 4);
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
    c->bytes.assign(c->labels.begin(), c->labels.end());
    for (int s = 0; s < kStored; ++s) {
      c->spans.emplace_back(c->bytes.data() + c->offsets[s], c->offsets[s + 1] - c->offsets[s]);
    }
    return c;
  }();
  return *corpus;
}

// Counters shared by the scans: cells per second of CPU time summed over the worker threads (the
// per-core speed, which stays meaningful when the machine is shared and wall time is not), cells
// and sequences per second of wall time.
void SetScanCounters(benchmark::State& state, const Corpus& c, double thread_cpu_seconds) {
  state.counters["cells_per_cpu_s"] =
      static_cast<double>(c.cells) * static_cast<double>(state.iterations()) / thread_cpu_seconds;
  state.counters["cells_per_s"] = benchmark::Counter(static_cast<double>(c.cells),
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.counters["seqs_per_s"] =
      benchmark::Counter(kStored, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SmithWatermanScan(benchmark::State& state) {
  const Corpus& c = GetCorpus();
  const int threads = static_cast<int>(state.range(0));
  std::vector<double> scores(kStored);
  const absl::Span<const int> query(c.query);
  double thread_cpu_seconds = 0;
  for (auto _ : state) {
    thread_cpu_seconds += OnThreads(threads, [&](int) {
#pragma omp for schedule(static)
      for (int s = 0; s < kStored; ++s) {
        const absl::Span<const int> stored(c.labels.data() + c.offsets[s],
                                           c.offsets[s + 1] - c.offsets[s]);
        scores[s] = SmithWatermanScore(query, stored, c.scoring);
      }
    });
    benchmark::DoNotOptimize(scores.data());
    benchmark::ClobberMemory();
  }
  SetScanCounters(state, c, thread_cpu_seconds);
  state.counters["mean_len"] = static_cast<double>(c.labels.size()) / kStored;
}
BENCHMARK(BM_SmithWatermanScan)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Arguments: kernel (0 SSE4.1, 1 AVX2), threads. Each thread bounds its half of the corpus with its
// own bounder, as LabelIndex::Search does.
void BM_BoundScan(benchmark::State& state) {
  const Corpus& c = GetCorpus();
  const SimdIsa isa = state.range(0) == 1 ? SimdIsa::kAvx2 : SimdIsa::kSse41;
  if (!SimdIsaSupported(isa)) {
    state.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  const int threads = static_cast<int>(state.range(1));
  std::vector<double> bounds(kStored);
  double thread_cpu_seconds = 0;
  for (auto _ : state) {
    thread_cpu_seconds += OnThreads(threads, [&](int t) {
      const size_t begin = static_cast<size_t>(kStored) * t / threads;
      const size_t end = static_cast<size_t>(kStored) * (t + 1) / threads;
      SmithWatermanBounder bounder(c.query, c.scoring, isa);
      bounder.Bounds(absl::MakeConstSpan(c.spans).subspan(begin, end - begin),
                     absl::MakeSpan(bounds).subspan(begin, end - begin));
    });
    benchmark::DoNotOptimize(bounds.data());
    benchmark::ClobberMemory();
  }
  SetScanCounters(state, c, thread_cpu_seconds);
  state.SetLabel(SimdIsaName(isa));
}
BENCHMARK(BM_BoundScan)
    ->ArgNames({"avx2", "threads"})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 1})
    ->Args({1, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

#ifdef GALLOP_HAVE_PARASAIL
using ParasailProfileFunction = parasail_result_t* (*)(const parasail_profile_t*, const char*, int,
                                                       int, int);
using ParasailPlainFunction = parasail_result_t* (*)(const char*, int, const char*, int, int, int,
                                                     const parasail_matrix_t*);
using ParasailProfileCreate = parasail_profile_t* (*)(const char*, int, const parasail_matrix_t*);

struct ParasailKernel {
  const char* name;
  ParasailProfileFunction with_profile;  // or
  ParasailPlainFunction plain;
  ParasailProfileCreate create;
};

const ParasailKernel kParasailKernels[] = {
    {"sw_striped_profile_avx2_256_16", parasail_sw_striped_profile_avx2_256_16, nullptr,
     parasail_profile_create_avx_256_16},
    {"sw_scan_profile_avx2_256_16", parasail_sw_scan_profile_avx2_256_16, nullptr,
     parasail_profile_create_avx_256_16},
    {"sw_striped_profile_sse41_128_16", parasail_sw_striped_profile_sse41_128_16, nullptr,
     parasail_profile_create_sse_128_16},
    {"sw_diag_avx2_256_16", nullptr, parasail_sw_diag_avx2_256_16, nullptr},
    {"sw_striped_avx2_256_16", nullptr, parasail_sw_striped_avx2_256_16, nullptr},
};

constexpr double kParasailScale = 100;

// The quantised integer scores of the bound scan as a parasail matrix over the alphabet A, B, ...
struct ParasailSetup {
  std::string alphabet;
  parasail_matrix_t* matrix = nullptr;
  int gap = 0;
  std::string query;
  std::vector<std::string> stored;
  std::vector<int32_t> expected;
};

constexpr int kChecked = 1000;

const ParasailSetup& GetParasail() {
  static const ParasailSetup* setup = [] {
    const Corpus& c = GetCorpus();
    auto* p = new ParasailSetup;
    for (int k = 0; k < kLabels; ++k) p->alphabet.push_back(static_cast<char>('A' + k));
    p->matrix = parasail_matrix_create(p->alphabet.c_str(), 1, -1);
    // parasail's 16-bit kernels lose points at the bound scan's own scale (about 1600 per match,
    // scores near 15 000; its reference parasail_sw agrees with the bound scan there), so both
    // score at kParasailScale here. Neither kernel's speed depends on the values.
    const SmithWatermanBounder quantised(c.query, c.scoring, BestSimdIsa(), kParasailScale);
    for (int a = 0; a < kLabels; ++a) {
      for (int b = 0; b < kLabels; ++b) {
        parasail_matrix_set_value(
            p->matrix, a, b,
            static_cast<int>(std::ceil(quantised.scale() * c.scoring.substitution(a, b))));
      }
    }
    p->gap = static_cast<int>(std::floor(quantised.scale() * c.scoring.gap));
    for (int l : c.query) p->query.push_back(p->alphabet[l]);
    for (const absl::Span<const uint8_t>& s : c.spans) {
      std::string text;
      for (uint8_t l : s) text.push_back(p->alphabet[l]);
      p->stored.push_back(std::move(text));
    }
    // The bound scan's integer scores of the first kChecked sequences, which each parasail kernel
    // is compared with (BM_ParasailScan's counter mismatches).
    SmithWatermanBounder bounder(c.query, c.scoring, BestSimdIsa(), kParasailScale);
    p->expected.resize(kChecked);
    bounder.IntegerScores(absl::MakeConstSpan(c.spans).first(kChecked),
                          absl::MakeSpan(p->expected));
    return p;
  }();
  return *setup;
}

// Arguments: kernel (index into kParasailKernels), threads.
void BM_ParasailScan(benchmark::State& state) {
  const Corpus& c = GetCorpus();
  const ParasailSetup& p = GetParasail();
  const ParasailKernel& kernel = kParasailKernels[state.range(0)];
  const int threads = static_cast<int>(state.range(1));
  std::vector<int> scores(kStored);
  double thread_cpu_seconds = 0;
  for (auto _ : state) {
    thread_cpu_seconds += OnThreads(threads, [&](int) {
      parasail_profile_t* profile =
          kernel.create ? kernel.create(p.query.data(), kQueryLength, p.matrix) : nullptr;
#pragma omp for schedule(static)
      for (int s = 0; s < kStored; ++s) {
        const std::string& stored = p.stored[s];
        parasail_result_t* r =
            profile ? kernel.with_profile(profile, stored.data(), static_cast<int>(stored.size()),
                                          p.gap, p.gap)
                    : kernel.plain(p.query.data(), kQueryLength, stored.data(),
                                   static_cast<int>(stored.size()), p.gap, p.gap, p.matrix);
        scores[s] = parasail_result_get_score(r);
        parasail_result_free(r);
      }
      if (profile) parasail_profile_free(profile);
    });
    benchmark::DoNotOptimize(scores.data());
    benchmark::ClobberMemory();
  }
  SetScanCounters(state, c, thread_cpu_seconds);
  int mismatches = 0;
  for (int s = 0; s < kChecked; ++s) mismatches += scores[s] != p.expected[s];
  state.counters["mismatches"] = mismatches;
  state.SetLabel(kernel.name);
}
BENCHMARK(BM_ParasailScan)
    ->ArgNames({"kernel", "threads"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
#endif  // GALLOP_HAVE_PARASAIL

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
