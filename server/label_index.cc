#include "server/label_index.h"

#include <omp.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/analysis/strain_histograms.h"
#include "core/method.h"
#include "core/similarity/alignment_bound.h"
#include "core/status_macros.h"

namespace gallop::server {
namespace {

// Strict total order of the ranking: descending score, then ascending id. Ids are unique, so the
// top k of any candidate set is unique and independent of scan order and thread count.
bool RanksBefore(const SearchHit& a, const SearchHit& b) {
  if (a.score != b.score) return a.score > b.score;
  return a.animation_id < b.animation_id;
}

// The k best hits seen so far, in a heap whose top is the worst of them.
class TopK {
 public:
  explicit TopK(size_t k) : k_(k) { heap_.reserve(k); }
  void Offer(const SearchHit& hit) {
    if (heap_.size() < k_) {
      heap_.push_back(hit);
      std::push_heap(heap_.begin(), heap_.end(), RanksBefore);
    } else if (RanksBefore(hit, heap_.front())) {
      std::pop_heap(heap_.begin(), heap_.end(), RanksBefore);
      heap_.back() = hit;
      std::push_heap(heap_.begin(), heap_.end(), RanksBefore);
    }
  }
  std::vector<SearchHit>& hits() { return heap_; }
  bool full() const { return heap_.size() >= k_; }
  // The k-th best score; full() only.
  double worst_score() const { return heap_.front().score; }
  // Whether a hit scoring `score` could still enter (ties may, by id).
  bool MightTake(double score) const { return !full() || score >= worst_score(); }

 private:
  size_t k_;
  std::vector<SearchHit> heap_;
};

// A candidate of the cascade with an upper bound of its ranking score.
struct PendingCandidate {
  double bound;
  int64_t id;
  size_t row;
};

// Heap order of the cascade: the top is the largest bound, ties by the smallest id. A strict total
// order (ids are unique), so the exact stage meets candidates in one order whatever the thread.
bool PendsAfter(const PendingCandidate& a, const PendingCandidate& b) {
  if (a.bound != b.bound) return a.bound < b.bound;
  return a.id > b.id;
}

std::vector<std::string> SortedUnique(std::vector<std::string> tags) {
  std::sort(tags.begin(), tags.end());
  tags.erase(std::unique(tags.begin(), tags.end()), tags.end());
  return tags;
}
}  // namespace

std::vector<FrameRange> KeyFrameRangesFromStarts(absl::Span<const int32_t> starts, int num_frames) {
  std::vector<FrameRange> ranges(starts.size());
  for (size_t k = 0; k < starts.size(); ++k) {
    ranges[k].first = starts[k];
    ranges[k].last = k + 1 < starts.size() ? starts[k + 1] - 1 : num_frames - 1;
  }
  return ranges;
}

absl::Status LabelIndex::Append(const storage::IndexedAnimation& animation, LabelIndex* index) {
  const std::string where = absl::StrCat("animation ", animation.animation_id);
  if (index->row_of_id_.contains(animation.animation_id)) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": listed twice"));
  }
  if (animation.labels.empty() || animation.labels.size() != animation.key_frame_starts.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": ", animation.labels.size(), " labels for ",
                     animation.key_frame_starts.size(), " key frames"));
  }
  if (!std::isfinite(animation.self_score) || animation.self_score < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": self-score ", animation.self_score, " is not finite and >= 0"));
  }
  if (index->labels_.size() + animation.labels.size() > std::numeric_limits<uint32_t>::max()) {
    return absl::ResourceExhaustedError("label index: more than 2^32 labels");
  }
  for (size_t k = 0; k < animation.labels.size(); ++k) {
    const int32_t label = animation.labels[k];
    if (label < 0 || label > 255) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": label ", label, " of key frame ", k, " is outside [0, 256)"));
    }
  }
  index->labels_.insert(index->labels_.end(), animation.labels.begin(), animation.labels.end());
  index->offsets_.push_back(static_cast<uint32_t>(index->labels_.size()));
  index->self_scores_.push_back(animation.self_score);
  index->row_of_id_.emplace(animation.animation_id, static_cast<uint32_t>(index->ids_.size()));
  index->ids_.push_back(animation.animation_id);
  auto entry = std::make_shared<Entry>();
  if (!animation.histograms.empty()) {
    const int bins = animation.histogram_bins;
    const size_t size = animation.histograms.size();
    const int rows = bins < 1 ? 0 : static_cast<int>(size / static_cast<size_t>(bins));
    if (bins < 1 || size % static_cast<size_t>(bins) != 0 || rows > animation.num_frames - 1) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": ", size, " histogram values are not rows of ", bins,
                       " bins for at most ", animation.num_frames - 1, " frames"));
    }
    entry->histograms =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            animation.histograms.data(), rows, bins);
  }
  entry->envelope = ComputeHistogramEnvelope(entry->histograms);
  entry->name = animation.name;
  entry->tags = SortedUnique(animation.tags);
  entry->num_frames = animation.num_frames;
  entry->frame_rate = animation.frame_rate;
  entry->key_frames = KeyFrameRangesFromStarts(animation.key_frame_starts, animation.num_frames);
  index->entries_.push_back(std::move(entry));
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const LabelIndex>> LabelIndex::Build(
    int64_t model_version, std::vector<storage::IndexedAnimation> animations) {
  auto index = std::shared_ptr<LabelIndex>(new LabelIndex());
  index->model_version_ = model_version;
  size_t total = 0;
  for (const storage::IndexedAnimation& a : animations) total += a.labels.size();
  index->labels_.reserve(total);
  index->offsets_.reserve(animations.size() + 1);
  index->self_scores_.reserve(animations.size());
  index->ids_.reserve(animations.size());
  index->entries_.reserve(animations.size());
  index->row_of_id_.reserve(animations.size());
  for (const storage::IndexedAnimation& a : animations)
    GALLOP_RETURN_IF_ERROR(Append(a, index.get()));
  return std::shared_ptr<const LabelIndex>(std::move(index));
}

absl::StatusOr<std::shared_ptr<const LabelIndex>> LabelIndex::WithAnimation(
    const storage::IndexedAnimation& animation) const {
  std::shared_ptr<LabelIndex> copy;
  if (Find(animation.animation_id).has_value()) {
    copy = std::const_pointer_cast<LabelIndex>(WithoutAnimation(animation.animation_id));
  } else {
    copy = std::shared_ptr<LabelIndex>(new LabelIndex(*this));
  }
  GALLOP_RETURN_IF_ERROR(Append(animation, copy.get()));
  return std::shared_ptr<const LabelIndex>(std::move(copy));
}

std::shared_ptr<const LabelIndex> LabelIndex::WithoutAnimation(int64_t id) const {
  const std::optional<size_t> gone = Find(id);
  if (!gone.has_value()) return std::shared_ptr<const LabelIndex>(new LabelIndex(*this));
  auto copy = std::shared_ptr<LabelIndex>(new LabelIndex());
  copy->model_version_ = model_version_;
  const size_t g = *gone;
  const uint32_t gone_len = offsets_[g + 1] - offsets_[g];
  copy->labels_.reserve(labels_.size() - gone_len);
  copy->labels_.insert(copy->labels_.end(), labels_.begin(), labels_.begin() + offsets_[g]);
  copy->labels_.insert(copy->labels_.end(), labels_.begin() + offsets_[g + 1], labels_.end());
  copy->offsets_.reserve(offsets_.size() - 1);
  for (size_t r = 1; r < offsets_.size(); ++r) {
    if (r - 1 == g) continue;
    copy->offsets_.push_back(r - 1 < g ? offsets_[r] : offsets_[r] - gone_len);
  }
  for (size_t r = 0; r < ids_.size(); ++r) {
    if (r == g) continue;
    copy->row_of_id_.emplace(ids_[r], static_cast<uint32_t>(copy->ids_.size()));
    copy->ids_.push_back(ids_[r]);
    copy->self_scores_.push_back(self_scores_[r]);
    copy->entries_.push_back(entries_[r]);
  }
  return copy;
}

std::shared_ptr<const LabelIndex> LabelIndex::WithMetadata(int64_t id, std::string name,
                                                           std::vector<std::string> tags) const {
  auto copy = std::shared_ptr<LabelIndex>(new LabelIndex(*this));
  if (const std::optional<size_t> row = Find(id); row.has_value()) {
    // Entries are shared with other index versions: the row gets a changed copy of its own.
    auto entry = std::make_shared<Entry>(*entries_[*row]);
    entry->name = std::move(name);
    entry->tags = std::move(tags);
    copy->entries_[*row] = std::move(entry);
  }
  return copy;
}

std::optional<size_t> LabelIndex::Find(int64_t id) const {
  const auto it = row_of_id_.find(id);
  if (it == row_of_id_.end()) return std::nullopt;
  return it->second;
}

std::vector<int> LabelIndex::LabelsAsInts(size_t row) const {
  const absl::Span<const uint8_t> l = labels(row);
  return std::vector<int>(l.begin(), l.end());
}

bool LabelIndex::HasTags(size_t row, absl::Span<const std::string> sorted_tags) const {
  const std::vector<std::string>& have = entries_[row]->tags;
  return std::includes(have.begin(), have.end(), sorted_tags.begin(), sorted_tags.end());
}

SearchResult LabelIndex::Search(absl::Span<const int> query, double query_self_score,
                                const ScoringScheme& scoring, const SearchOptions& options) const {
  assert(options.top_k >= 1);
  const std::vector<std::string> required = SortedUnique(options.required_tags);
  const size_t n = ids_.size();
  const int threads = n >= options.parallel_threshold ? std::max(1, options.threads) : 1;
  size_t longest = 0;
  for (size_t r = 0; r < n; ++r) longest = std::max<size_t>(longest, offsets_[r + 1] - offsets_[r]);

  const bool fused = options.histogram_weight > 0 && options.query_histograms != nullptr;
  const double w = options.histogram_weight;
  std::vector<TopK> partial(threads, TopK(static_cast<size_t>(options.top_k)));
  std::vector<int64_t> counts(threads, 0);
  std::vector<int64_t> alignments(threads, 0);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    const size_t begin = n * t / nt;
    const size_t end = n * (t + 1) / nt;
    // SmithWatermanScore takes int labels; widening into one reused buffer per thread keeps the
    // index at one byte per label without an allocation per candidate.
    std::vector<int> candidate(longest);
    TopK& top = partial[t];
    std::optional<HistogramChannel> matcher;
    if (fused) {
      matcher.emplace(*options.query_histograms, options.query_frame_rate, options.model);
    }
    // The exact Smith-Waterman score and rho of row r, as the brute force and the cascade share it.
    const auto exact = [&](size_t r) {
      const uint32_t first = offsets_[r];
      const uint32_t len = offsets_[r + 1] - first;
      for (uint32_t i = 0; i < len; ++i) candidate[i] = labels_[first + i];
      SearchHit hit;
      hit.row = r;
      hit.animation_id = ids_[r];
      hit.delta_ab = SmithWatermanScore(query, absl::MakeConstSpan(candidate.data(), len), scoring);
      hit.delta_bb = self_scores_[r];
      // The same expression as ComputeSimilarity, so the scan's rho equals the rho of the full
      // alignment bit for bit.
      if (query_self_score > 0 && hit.delta_bb > 0) {
        hit.rho = hit.delta_ab / std::sqrt(query_self_score * hit.delta_bb);
      }
      hit.score = hit.rho;
      return hit;
    };
    // Fused ranking: the histogram affinity is a subsequence DTW, hundreds of times the cost of the
    // Smith-Waterman score; since it is at most 1, a candidate whose score could not reach the k-th
    // best even with affinity 1 is never aligned (false), and one that could is aligned with an
    // early stop. Skipping them changes nothing: each is below this thread's k-th best, so below
    // the global one too. The cascade passes the candidate's envelope: two upper bounds of the
    // affinity from it, in order of cost (O(bins), then O(query frames x bins), against the DTW's
    // O(query frames x candidate frames x bins)), skip candidates the same way before the DTW,
    // and the DTW stops sooner with it. The brute force passes null.
    int64_t aligned = 0;
    const auto offer_fused = [&](SearchHit& hit, const HistogramEnvelope* envelope) {
      if (!top.MightTake(MotionScore(w, hit.rho, 1.0))) return false;
      if (envelope != nullptr && top.full() &&
          (!top.MightTake(MotionScore(w, hit.rho, matcher->CoarseAffinityBound(*envelope))) ||
           !top.MightTake(MotionScore(w, hit.rho, matcher->AffinityBound(*envelope))))) {
        return true;
      }
      // The affinity this candidate needs to reach the k-th best score, less a margin far above
      // rounding, so that a candidate given up on scores strictly below it.
      const double at_least = top.full() ? (top.worst_score() - (1 - w) * hit.rho) / w - 1e-9 : 0;
      ++aligned;
      const std::optional<double> affinity = matcher->Affinity(
          entries_[hit.row]->histograms, entries_[hit.row]->frame_rate, at_least, envelope);
      if (affinity.has_value()) {
        hit.histogram_affinity = *affinity;
        hit.score = MotionScore(w, hit.rho, *affinity);
        top.Offer(hit);
      }
      return true;
    };
    int64_t count = 0;
    if (options.cascade) {
      // Stage 1, for every candidate: the integer SIMD upper bound of delta_ab, turned into one of
      // the ranking score (rho is monotone in delta_ab, the score in rho and the affinity <= 1).
      // The envelope bounds of the affinity wait for stage 2: for every candidate they would cost
      // more than the DTWs they save.
      std::vector<size_t> rows;
      std::vector<absl::Span<const uint8_t>> sequences;
      rows.reserve(end - begin);
      sequences.reserve(end - begin);
      for (size_t r = begin; r < end; ++r) {
        if (ids_[r] == options.exclude_id) continue;
        if (!required.empty() && !HasTags(r, required)) continue;
        rows.push_back(r);
        sequences.push_back(labels(r));
      }
      count = static_cast<int64_t>(rows.size());
      std::vector<double> bounds(rows.size());
      SmithWatermanBounder bounder(query, scoring);
      bounder.Bounds(sequences, absl::MakeSpan(bounds));
      std::vector<PendingCandidate> pending;
      pending.reserve(rows.size());
      for (size_t c = 0; c < rows.size(); ++c) {
        const size_t r = rows[c];
        double rho_bound = 0;
        if (query_self_score > 0 && self_scores_[r] > 0) {
          rho_bound = bounds[c] / std::sqrt(query_self_score * self_scores_[r]);
        }
        if (options.min_rho.has_value() && rho_bound < *options.min_rho) continue;
        const double bound =
            fused && std::isfinite(rho_bound) ? MotionScore(w, rho_bound, 1.0) : rho_bound;
        pending.push_back({bound, ids_[r], r});
      }
      // Stage 2, exact: candidates in descending bound (ties by ascending id) until the bound of
      // the next cannot reach the k-th best exact score; the rest are never aligned.
      std::make_heap(pending.begin(), pending.end(), PendsAfter);
      while (!pending.empty()) {
        std::pop_heap(pending.begin(), pending.end(), PendsAfter);
        const PendingCandidate next = pending.back();
        pending.pop_back();
        if (!top.MightTake(next.bound)) break;
        SearchHit hit = exact(next.row);
        if (options.min_rho.has_value() && hit.rho < *options.min_rho) continue;
        if (fused) {
          offer_fused(hit, &entries_[next.row]->envelope);
        } else {
          top.Offer(hit);
        }
      }
    } else {
      // The brute force: the exact score of every candidate.
      std::vector<SearchHit> by_rho;
      if (fused) by_rho.reserve(end - begin);
      for (size_t r = begin; r < end; ++r) {
        if (ids_[r] == options.exclude_id) continue;
        if (!required.empty() && !HasTags(r, required)) continue;
        ++count;
        SearchHit hit = exact(r);
        if (options.min_rho.has_value() && hit.rho < *options.min_rho) continue;
        if (fused) {
          by_rho.push_back(hit);  // scored below, best rho first
        } else {
          top.Offer(hit);
        }
      }
      // In descending rho, once one candidate cannot reach the k-th best, no later one can.
      std::sort(by_rho.begin(), by_rho.end(), [](const SearchHit& a, const SearchHit& b) {
        return a.rho != b.rho ? a.rho > b.rho : a.animation_id < b.animation_id;
      });
      for (SearchHit& hit : by_rho) {
        if (!offer_fused(hit, nullptr)) break;
      }
    }
    counts[t] = count;
    alignments[t] = aligned;
  }

  SearchResult result;
  for (int t = 0; t < threads; ++t) {
    result.candidates += counts[t];
    result.histogram_alignments += alignments[t];
    result.hits.insert(result.hits.end(), partial[t].hits().begin(), partial[t].hits().end());
  }
  std::sort(result.hits.begin(), result.hits.end(), RanksBefore);
  if (result.hits.size() > static_cast<size_t>(options.top_k)) result.hits.resize(options.top_k);
  if (options.significance) AddSignificance(query, query_self_score, scoring, options, &result);
  return result;
}

double LabelIndex::FullScore(size_t row, absl::Span<const int> query, double query_self_score,
                             const ScoringScheme& scoring, const SearchOptions& options,
                             HistogramChannel* matcher, std::vector<int>* buffer) const {
  const uint32_t first = offsets_[row];
  const uint32_t len = offsets_[row + 1] - first;
  buffer->resize(len);
  for (uint32_t i = 0; i < len; ++i) (*buffer)[i] = labels_[first + i];
  const double delta_ab = SmithWatermanScore(query, *buffer, scoring);
  double rho = 0;
  if (query_self_score > 0 && self_scores_[row] > 0) {
    rho = delta_ab / std::sqrt(query_self_score * self_scores_[row]);
  }
  if (matcher == nullptr) return rho;
  return MotionScore(options.histogram_weight, rho,
                     *matcher->Affinity(entries_[row]->histograms, entries_[row]->frame_rate));
}

void LabelIndex::AddSignificance(absl::Span<const int> query, double query_self_score,
                                 const ScoringScheme& scoring, const SearchOptions& options,
                                 SearchResult* result) const {
  if (result->candidates < kMinNullScores) return;
  const std::vector<std::string> required = SortedUnique(options.required_tags);
  const size_t stride =
      (static_cast<size_t>(result->candidates) + kSignificanceSample - 1) / kSignificanceSample;
  std::vector<size_t> sample;
  size_t seen = 0;
  for (size_t r = 0; r < ids_.size(); ++r) {
    if (ids_[r] == options.exclude_id) continue;
    if (!required.empty() && !HasTags(r, required)) continue;
    if (seen++ % stride == 0) sample.push_back(r);
  }
  const bool fused = options.histogram_weight > 0 && options.query_histograms != nullptr;
  std::vector<double> scores(sample.size());
  const int threads = sample.size() >= 64 && fused ? std::max(1, options.threads) : 1;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    std::optional<HistogramChannel> matcher;
    if (fused) {
      matcher.emplace(*options.query_histograms, options.query_frame_rate, options.model);
    }
    std::vector<int> buffer;
#pragma omp for schedule(dynamic)
    for (size_t i = 0; i < sample.size(); ++i) {
      scores[i] = FullScore(sample[i], query, query_self_score, scoring, options,
                            matcher ? &*matcher : nullptr, &buffer);
    }
  }
  for (double& s : scores) s = ChanceScale(s);
  const absl::StatusOr<SearchSignificance> fit = SearchEValues(scores);
  if (!fit.ok()) return;
  result->chance = fit->fit;
  const double n = static_cast<double>(result->candidates);
  for (SearchHit& hit : result->hits) {
    hit.e_value = n * GumbelSurvival(fit->fit, ChanceScale(hit.score));
  }
}

}  // namespace gallop::server
