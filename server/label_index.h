// The in-memory query index of one model version: every stored animation's key-frame label
// sequence in one contiguous byte array (labels < 256; K <= 64) with offsets, self-scores and
// ids in parallel arrays, plus the metadata a result needs (name, tags, key-frame frame ranges).
// A query is a Smith-Waterman score scan over all candidates (docs/method.md#smith-waterman): an
// integer SIMD upper bound of every candidate's score, then the exact double score of the few
// whose bound can still reach the top k (the exact cascade; with histograms weighed in, their DTW
// only where bounds from the candidate's per-bin histogram envelope can still reach it), with no
// allocation per candidate, split over two threads for large corpora, top-k by rho kept in a
// bounded heap; only the k winners are aligned again with a traceback by the caller. The index is
// immutable: an ingest or delete builds a new one (copy-on-write, O(n) memcpy and pointer copies;
// the per-animation metadata is shared between versions), so readers hold a std::shared_ptr<const
// LabelIndex> snapshot and never lock.
#ifndef GALLOP_SERVER_LABEL_INDEX_H_
#define GALLOP_SERVER_LABEL_INDEX_H_

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/analysis/histogram_envelope.h"
#include "core/analysis/strain_histograms.h"
#include "core/histogram_channel.h"
#include "core/similarity/alignment.h"
#include "core/similarity/motion_model.h"
#include "core/similarity/significance.h"
#include "storage/store.h"

namespace gallop::server {

struct SearchOptions {
  // Results wanted, >= 1.
  int top_k = 10;
  // Keep only hits with rho >= min_rho; nullopt keeps every candidate (rho = 0 included).
  std::optional<double> min_rho;
  // Only animations carrying every one of these tags (any order, duplicates ignored).
  std::vector<std::string> required_tags;
  // Leave this animation out of the results and the candidate count; 0 for none.
  int64_t exclude_id = 0;
  // The weight of the strain-histogram affinity in the score results are ranked by
  // (MotionScore), in [0, 1]; 0 ranks by rho. With a weight > 0, `query_histograms` (the query's
  // Analysis::histograms, which must outlive the call) are searched within each candidate's.
  double histogram_weight = 0;
  const Eigen::MatrixXd* query_histograms = nullptr;
  // The query's frame rate, frames per second (for the frame codes).
  double query_frame_rate = 0;
  // The serving model, or null: when it has a frame codebook the histogram channel is the
  // Smith-Waterman rho of the frame codes rather than the subsequence DTW (HistogramChannel).
  // Must outlive the call.
  const MotionModel* model = nullptr;
  // Threads of the scan (>= 1) once the index holds at least `parallel_threshold` sequences;
  // below it the scan runs on the calling thread (a thread team costs more than it saves).
  int threads = 2;
  size_t parallel_threshold = 2048;
  // Rank through the exact cascade (docs/method.md#the-exact-cascade): an integer SIMD upper
  // bound of every candidate's score, then the exact score only of those whose bound can still
  // reach the k best. false scores every candidate exactly (the brute force the cascade is tested
  // against). The results are the same bit for bit either way.
  bool cascade = true;
  // Give each hit an E-value (SearchHit::e_value). Costs the full score of up to
  // kSignificanceSample candidates more (the scan abandons most histogram alignments early).
  bool significance = true;
};

// Candidates whose full scores make the chance distribution E-values are read from: every
// ceil(candidates / this)-th candidate in row order.
inline constexpr size_t kSignificanceSample = 256;

struct SearchHit {
  // Row of the hit in the index that produced it.
  size_t row = 0;
  int64_t animation_id = 0;
  // rho = delta_ab / sqrt(delta_aa * delta_bb), 0 when either self-score is 0.
  double rho = 0;
  double delta_ab = 0;
  double delta_bb = 0;
  // What the hits are ranked by: rho, or MotionScore(histogram_weight, rho, histogram_affinity)
  // when the search weighs in histograms (then histogram_affinity is set).
  double score = 0;
  std::optional<double> histogram_affinity;
  // The expected number of candidates unrelated to the query that score at least `score` by
  // chance: candidates x P(S >= score) under a Gumbel distribution fitted to the scores of a
  // sample of the candidates (core/similarity/significance.h). Unset when the search was asked
  // for none or the sample, less its hits, holds fewer than kMinNullScores scores or no spread.
  std::optional<double> e_value;
};

struct SearchResult {
  // Best first: descending score, ties by ascending id. At most top_k.
  std::vector<SearchHit> hits;
  // Animations that passed the tag filter and the exclusion.
  int64_t candidates = 0;
  // Histogram-channel alignments the scan started (subsequence DTWs or frame-code alignments,
  // abandoned ones included; not those of the E-value sample): what the cascade's bounds left to
  // align, for diagnostics. 0 without a histogram weight.
  int64_t histogram_alignments = 0;
  // The chance distribution behind the hits' E-values, when they have them.
  std::optional<GumbelFit> chance;
};

// Key frame k covers [starts[k], starts[k + 1] - 1]; the last one ends at num_frames - 1.
// `starts` must be ascending with starts[0] == 0 and < num_frames (as storage guarantees).
std::vector<FrameRange> KeyFrameRangesFromStarts(absl::Span<const int32_t> starts, int num_frames);

class LabelIndex {
 public:
  // The index of `model_version` over `animations` (any order; LoadLabelSequences gives them in
  // ascending id). INVALID_ARGUMENT (naming the animation) for a label outside [0, 256), a
  // negative or non-finite self-score, a key-frame count that differs from the label count,
  // histograms that are not rows of bins for at most frames - 1 frames, or a repeated id.
  static absl::StatusOr<std::shared_ptr<const LabelIndex>> Build(
      int64_t model_version, std::vector<storage::IndexedAnimation> animations);

  // A new index with `animation` added at the end (replacing an entry with the same id).
  // Same validation as Build.
  absl::StatusOr<std::shared_ptr<const LabelIndex>> WithAnimation(
      const storage::IndexedAnimation& animation) const;
  // A new index without `id`; a copy of this one when `id` is absent.
  std::shared_ptr<const LabelIndex> WithoutAnimation(int64_t id) const;
  // A new index in which row `id` carries `name` and `tags` (sorted, unique), everything else
  // unchanged (same row order); a copy of this one when `id` is absent.
  std::shared_ptr<const LabelIndex> WithMetadata(int64_t id, std::string name,
                                                 std::vector<std::string> tags) const;

  int64_t model_version() const { return model_version_; }
  size_t size() const { return ids_.size(); }
  // Row of `id`, or nullopt.
  std::optional<size_t> Find(int64_t id) const;

  // Accessors of one row, 0 <= row < size().
  int64_t id(size_t row) const { return ids_[row]; }
  absl::Span<const uint8_t> labels(size_t row) const {
    return absl::MakeConstSpan(labels_.data() + offsets_[row], offsets_[row + 1] - offsets_[row]);
  }
  std::vector<int> LabelsAsInts(size_t row) const;
  double self_score(size_t row) const { return self_scores_[row]; }
  const std::string& name(size_t row) const { return entries_[row]->name; }
  const std::vector<std::string>& tags(size_t row) const { return entries_[row]->tags; }
  int num_frames(size_t row) const { return entries_[row]->num_frames; }
  // The frame range of each key frame of the row's animation.
  const std::vector<FrameRange>& key_frames(size_t row) const { return entries_[row]->key_frames; }
  // The row's strain histograms (up to frames - 1 rows of bins), 0 x 0 when none were stored.
  const Eigen::MatrixXd& histograms(size_t row) const { return entries_[row]->histograms; }
  // The per-bin envelope of the row's histograms (ComputeHistogramEnvelope), which bounds the
  // histogram affinity of any query within them (the cascade's histogram stage).
  const HistogramEnvelope& histogram_envelope(size_t row) const { return entries_[row]->envelope; }
  // The row's frame rate, frames per second (IndexedAnimation::frame_rate).
  double frame_rate(size_t row) const { return entries_[row]->frame_rate; }

  // Ranks every candidate by its Smith-Waterman similarity to `query` (labels in [0, K) with K
  // the size of scoring.substitution) whose self-score is `query_self_score`
  // (SmithWatermanScore(query, query)). Deterministic: the result does not depend on the row
  // order or the thread count. Thread-safe.
  SearchResult Search(absl::Span<const int> query, double query_self_score,
                      const ScoringScheme& scoring, const SearchOptions& options) const;

  // Bytes of the contiguous label array (for diagnostics).
  size_t label_bytes() const { return labels_.size(); }

 private:
  // What a result needs besides the scan arrays; immutable and shared between index copies.
  struct Entry {
    std::string name;
    std::vector<std::string> tags;  // sorted, unique
    int num_frames = 0;
    std::vector<FrameRange> key_frames;
    Eigen::MatrixXd histograms;
    HistogramEnvelope envelope;  // of `histograms`: 8 x bins bytes
    double frame_rate = 0;
  };

  LabelIndex() = default;
  // The score the scan would give row `row` with nothing abandoned early.
  double FullScore(size_t row, absl::Span<const int> query, double query_self_score,
                   const ScoringScheme& scoring, const SearchOptions& options,
                   HistogramChannel* matcher, std::vector<int>* buffer) const;
  // SearchResult::chance and every hit's E-value (SearchOptions::significance).
  void AddSignificance(absl::Span<const int> query, double query_self_score,
                       const ScoringScheme& scoring, const SearchOptions& options,
                       SearchResult* result) const;
  static absl::Status Append(const storage::IndexedAnimation& animation, LabelIndex* index);
  bool HasTags(size_t row, absl::Span<const std::string> sorted_tags) const;

  int64_t model_version_ = 0;
  std::vector<uint8_t> labels_;
  // size() + 1 entries; row r's labels are labels_[offsets_[r], offsets_[r + 1]).
  std::vector<uint32_t> offsets_ = {0};
  std::vector<double> self_scores_;
  std::vector<int64_t> ids_;
  std::vector<std::shared_ptr<const Entry>> entries_;
  absl::flat_hash_map<int64_t, uint32_t> row_of_id_;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_LABEL_INDEX_H_
