#include "tests/bench/synthetic_corpus.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/similarity/motion_model.h"
#include "core/status_macros.h"
#include "core/status_util.h"

namespace gallop::bench {
namespace {

// Each synthetic row's own generator: the same row whatever was written before it.
std::mt19937_64 RowGenerator(uint64_t seed, int64_t index) {
  std::seed_seq sequence{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                         static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32)};
  return std::mt19937_64(sequence);
}

// A label drawn with probability proportional to its weight; `cumulative` holds the running
// sums of `count` positive weights.
int DrawLabel(const double* cumulative, int count, std::mt19937_64& rng) {
  const double u = std::uniform_real_distribution<double>(0, cumulative[count - 1])(rng);
  const double* at = std::upper_bound(cumulative, cumulative + count, u);
  return static_cast<int>(std::min<ptrdiff_t>(at - cumulative, count - 1));
}

// Running sums of each run of `width` weights.
void Accumulate(std::vector<double>& weights, size_t width) {
  for (size_t row = 0; row < weights.size(); row += width) {
    for (size_t i = 1; i < width; ++i) weights[row + i] += weights[row + i - 1];
  }
}

void CountLabels(const std::vector<int32_t>& labels, CorpusStatistics& stats) {
  const int k = stats.num_clusters;
  for (size_t i = 0; i < labels.size(); ++i) {
    const int label = labels[i];
    if (label < 0 || label >= k) continue;
    if (i == 0) {
      stats.first_label_weights[label] += 1;
    } else if (labels[i - 1] >= 0 && labels[i - 1] < k) {
      stats.transition_weights[static_cast<size_t>(labels[i - 1]) * k + label] += 1;
    }
  }
}

// The template's histogram rows with each bin scaled by a log-normal factor, rows renormalised.
std::vector<double> PerturbedHistograms(const storage::IndexedAnimation& t, std::mt19937_64& rng) {
  std::vector<double> out = t.histograms;
  if (t.histogram_bins <= 0) return out;
  std::normal_distribution<double> normal(0, 1);
  const size_t bins = static_cast<size_t>(t.histogram_bins);
  for (size_t row = 0; row + bins <= out.size(); row += bins) {
    double sum = 0;
    for (size_t b = 0; b < bins; ++b) sum += (out[row + b] *= std::exp(0.25 * normal(rng)));
    if (sum <= 0) continue;
    for (size_t b = 0; b < bins; ++b) out[row + b] /= sum;
  }
  return out;
}

}  // namespace

absl::StatusOr<CorpusStatistics> FitCorpusStatistics(storage::Store& store) {
  GALLOP_ASSIGN_OR_RETURN(storage::ModelRecord record, store.GetActiveModel());
  GALLOP_ASSIGN_OR_RETURN(MotionModel model, MotionModel::Deserialize(record.blob));
  GALLOP_ASSIGN_OR_RETURN(std::vector<storage::IndexedAnimation> labelled,
                          store.LoadLabelSequences(record.version));
  GALLOP_ASSIGN_OR_RETURN(std::vector<storage::StoredAnalysisOptions> options,
                          store.ListAnalysisOptions());
  std::map<int64_t, const storage::StoredAnalysisOptions*> options_of;
  for (const storage::StoredAnalysisOptions& o : options) options_of[o.animation_id] = &o;

  CorpusStatistics stats;
  stats.model_version = record.version;
  stats.num_clusters = model.num_clusters();
  stats.scoring = model.scoring();
  const size_t k = static_cast<size_t>(stats.num_clusters);
  stats.first_label_weights.assign(k, kLabelPseudoCount);
  stats.transition_weights.assign(k * k, kLabelPseudoCount);
  for (storage::IndexedAnimation& a : labelled) {
    const auto it = options_of.find(a.animation_id);
    if (it == options_of.end() || a.labels.empty()) continue;
    CountLabels(a.labels, stats);
    stats.template_frame_rates.push_back(it->second->frame_rate);
    stats.template_options_json.push_back(it->second->options_json);
    stats.templates.push_back(std::move(a));
  }
  Accumulate(stats.first_label_weights, k);
  Accumulate(stats.transition_weights, k);
  if (stats.templates.empty()) {
    return absl::FailedPreconditionError(
        absl::StrCat("no animation is labelled under the active model version ", record.version,
                     ": ingest real animations first"));
  }
  return stats;
}

storage::NewAnimation SynthesiseAnimation(const CorpusStatistics& stats, uint64_t seed,
                                          int64_t index) {
  std::mt19937_64 rng = RowGenerator(seed, index);
  const size_t pick = std::uniform_int_distribution<size_t>(0, stats.templates.size() - 1)(rng);
  const storage::IndexedAnimation& t = stats.templates[pick];
  const int k = stats.num_clusters;

  storage::NewAnimation a;
  a.name = absl::StrCat("synthetic-", index);
  a.tags = {"synthetic", absl::StrCat("group-", index % 10)};
  a.frame_rate = stats.template_frame_rates[pick];
  a.num_vertices = 3;
  a.num_triangles = 1;
  a.frames.resize(static_cast<size_t>(t.num_frames));
  for (int p = 0; p < t.num_frames; ++p) a.frames[p] = absl::StrCat("synthetic ", index, ":", p);
  a.analysis.temporal.boundaries = {0};
  a.analysis.temporal.segment_ds = {0};
  a.analysis.options_json = stats.template_options_json[pick];
  a.analysis.histogram_bins = t.histogram_bins;
  a.analysis.histograms = PerturbedHistograms(t, rng);

  const size_t key_frames = t.key_frame_starts.size();
  std::vector<int> labels(key_frames);
  for (size_t i = 0; i < key_frames; ++i) {
    const double* cumulative =
        i == 0 ? stats.first_label_weights.data()
               : stats.transition_weights.data() + static_cast<size_t>(labels[i - 1]) * k;
    labels[i] = DrawLabel(cumulative, k, rng);
    KeyFrame key;
    key.first_frame = t.key_frame_starts[i];
    key.last_frame = i + 1 < key_frames ? t.key_frame_starts[i + 1] - 1 : t.num_frames - 1;
    key.graph.kinds = {NodeKind::kRigid};
    key.graph.sizes = {1};
    a.evolving_graph.key_frames.push_back(std::move(key));
  }
  a.model_version = stats.model_version;
  a.labels = storage::AnimationLabels{0, std::vector<int32_t>(labels.begin(), labels.end()),
                                      SmithWatermanScore(labels, labels, stats.scoring)};
  return a;
}

absl::Status WriteCorpus(storage::Store& store, const CorpusStatistics& stats, uint64_t seed,
                         int64_t first_index, int64_t count,
                         const std::function<void(int64_t done)>& progress) {
  const int64_t step = std::max<int64_t>(1, count / 100);
  for (int64_t i = 0; i < count; ++i) {
    absl::StatusOr<storage::InsertedAnimation> inserted =
        store.InsertAnimation(SynthesiseAnimation(stats, seed, first_index + i));
    if (!inserted.ok()) {
      return Annotate(inserted.status(), absl::StrCat("synthetic animation ", first_index + i, " (",
                                                      i, " of ", count, " written)"));
    }
    if (progress && ((i + 1) % step == 0 || i + 1 == count)) progress(i + 1);
  }
  return absl::OkStatus();
}

}  // namespace gallop::bench
