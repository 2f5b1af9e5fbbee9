// LabelIndex::Search (server/label_index.h) over 10 000 and 100 000 random stored sequences of
// 5-60 labels (normal around 20, K = 8 cluster affinities, fixed seed), a query of 20 labels,
// top 10 with E-values, two threads: the exact cascade (SIMD bound, then exact scores of the
// survivors) against the brute force (the exact score of every candidate). Both return the same
// results; the benchmark checks it once per corpus size.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "core/similarity/alignment.h"
#include "server/label_index.h"
#include "tests/scoring_support.h"

namespace gallop::server {
namespace {

constexpr int kLabels = 8;
constexpr int kQueryLength = 20;

struct Setup {
  ScoringScheme scoring;
  std::vector<int> query;
  double query_self = 0;
  std::shared_ptr<const LabelIndex> index;
};

const Setup& GetSetup(int stored) {
  static std::map<int, Setup>* setups = new std::map<int, Setup>;
  auto it = setups->find(stored);
  if (it != setups->end()) return it->second;
  Setup& s = (*setups)[stored];
  std::mt19937 rng(20240601);
  s.scoring = ClusterScoring(kLabels, rng, 4);
  std::uniform_int_distribution<int> label(0, kLabels - 1);
  std::normal_distribution<double> length(20, 8);
  for (int i = 0; i < kQueryLength; ++i) s.query.push_back(label(rng));
  s.query_self = SmithWatermanScore(s.query, s.query, s.scoring);
  std::vector<storage::IndexedAnimation> animations(stored);
  for (int a = 0; a < stored; ++a) {
    storage::IndexedAnimation& x = animations[a];
    x.animation_id = a + 1;
    const int n = std::clamp(static_cast<int>(std::lround(length(rng))), 5, 60);
    std::vector<int> labels(n);
    for (int& l : labels) l = label(rng);
    x.labels.assign(labels.begin(), labels.end());
    for (int k = 0; k < n; ++k) x.key_frame_starts.push_back(k);
    x.num_frames = n;
    x.self_score = SmithWatermanScore(labels, labels, s.scoring);
  }
  s.index = *LabelIndex::Build(1, std::move(animations));
  SearchOptions cascade, brute;
  brute.cascade = false;
  const SearchResult a = s.index->Search(s.query, s.query_self, s.scoring, cascade);
  const SearchResult b = s.index->Search(s.query, s.query_self, s.scoring, brute);
  for (size_t h = 0; h < b.hits.size(); ++h) {
    if (a.hits.size() != b.hits.size() || a.hits[h].animation_id != b.hits[h].animation_id ||
        a.hits[h].score != b.hits[h].score || a.hits[h].e_value != b.hits[h].e_value) {
      std::fprintf(stderr, "the cascade differs from the brute force at hit %zu\n", h);
      std::abort();
    }
  }
  return s;
}

// Arguments: stored sequences, cascade (1) or brute force (0), threads.
void BM_LabelIndexSearch(benchmark::State& state) {
  const Setup& s = GetSetup(static_cast<int>(state.range(0)));
  SearchOptions options;
  options.cascade = state.range(1) == 1;
  options.threads = static_cast<int>(state.range(2));
  for (auto _ : state) {
    SearchResult r = s.index->Search(s.query, s.query_self, s.scoring, options);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_LabelIndexSearch)
    ->ArgNames({"stored", "cascade", "threads"})
    ->ArgsProduct({{10000, 100000}, {0, 1}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gallop::server

BENCHMARK_MAIN();
