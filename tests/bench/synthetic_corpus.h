// Benchmark corpora of any size written straight into a store, with the statistics of the real
// analyses already in it: the query index and the scan see rows whose label sequences, key-frame
// structure and strain histograms look like those of real uploads, so the scale figures of
// service_bench are taken on a real server over a realistic corpus without analysing a million
// meshes. The synthesised rows' frames are placeholders, not Draco: export and re-analysis of
// them fail, which the benchmarks never ask for.
#ifndef GALLOP_TESTS_BENCH_SYNTHETIC_CORPUS_H_
#define GALLOP_TESTS_BENCH_SYNTHETIC_CORPUS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/similarity/alignment.h"
#include "storage/store.h"

namespace gallop::bench {

// What the synthesised rows are drawn from, fitted on the store's labelled (real) animations
// under its active model.
struct CorpusStatistics {
  int64_t model_version = 0;
  int num_clusters = 0;
  ScoringScheme scoring;
  // The real rows the others are modelled on: key-frame structure, frame count, frame rate,
  // analysis options and histograms are taken from one of them, drawn uniformly.
  std::vector<storage::IndexedAnimation> templates;
  std::vector<double> template_frame_rates;
  std::vector<std::string> template_options_json;
  // A first-order Markov chain of labels: the first label's counts and the counts of each label
  // after each other one (row-major, num_clusters^2), plus kLabelPseudoCount each, as running
  // sums over each row (the last entry of a row is its total).
  std::vector<double> first_label_weights;
  std::vector<double> transition_weights;
};

// Added to every count of the label chain: labels never seen after a given one stay possible.
inline constexpr double kLabelPseudoCount = 0.05;

// Fits CorpusStatistics on the animations labelled under the active model. FAILED_PRECONDITION
// when there is no active model or no labelled animation with stored options.
absl::StatusOr<CorpusStatistics> FitCorpusStatistics(storage::Store& store);

// The synthetic animation number `index` (>= 0): a template's frame count, key-frame starts and
// frame rate; labels drawn from the chain, one per key frame; the template's histogram rows, each
// bin scaled by exp(0.25 N(0, 1)) and the row renormalised; labels under the active model with
// their Smith-Waterman self-score. Deterministic in (seed, index), whatever the order of calls.
storage::NewAnimation SynthesiseAnimation(const CorpusStatistics& stats, uint64_t seed,
                                          int64_t index);

// Inserts SynthesiseAnimation(stats, seed, first_index + i) for i in [0, count), calling
// `progress(done)` about every percent (and at the end). The first error stops it, with the
// number of rows written so far in the message.
absl::Status WriteCorpus(storage::Store& store, const CorpusStatistics& stats, uint64_t seed,
                         int64_t first_index, int64_t count,
                         const std::function<void(int64_t done)>& progress = {});

}  // namespace gallop::bench

#endif  // GALLOP_TESTS_BENCH_SYNTHETIC_CORPUS_H_
