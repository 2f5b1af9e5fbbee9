#include "server/query_ranking.h"

#include <algorithm>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/method.h"
#include "core/status_macros.h"
#include "server/proto_convert.h"

namespace gallop::server {
namespace {

// A result for row `row` of `index` (animation `id`) with its name and tags, appended to
// `response`.
v1::QueryResult* AddResult(const LabelIndex& index, size_t row, int64_t id,
                           v1::QueryResponse* response) {
  v1::QueryResult* r = response->add_results();
  r->set_animation_id(id);
  r->set_name(index.name(row));
  for (const std::string& tag : index.tags(row)) r->add_tags(tag);
  return r;
}

// The Smith-Waterman part of a result: alignment with traceback of the two label sequences.
void FillSmithWaterman(absl::Span<const int> query, absl::Span<const int> target,
                       const ScoringScheme& scoring, absl::Span<const FrameRange> query_frames,
                       absl::Span<const FrameRange> target_frames, v1::QueryResult* out) {
  const Similarity s = ComputeSimilarity(query, target, scoring);
  out->set_rho(s.rho);
  out->set_delta_ab(s.delta_ab);
  out->set_delta_aa(s.delta_aa);
  out->set_delta_bb(s.delta_bb);
  MatchesToProto(s.alignment.pairs, query_frames, target_frames, out->mutable_matches());
  if (!s.alignment.pairs.empty()) {
    FrameRangeToProto(
        {query_frames[s.alignment.a_begin].first, query_frames[s.alignment.a_end - 1].last},
        out->mutable_query_span());
    FrameRangeToProto(
        {target_frames[s.alignment.b_begin].first, target_frames[s.alignment.b_end - 1].last},
        out->mutable_target_span());
  }
}

// A candidate of the DTW ranking.
struct DtwCandidate {
  double distance;
  int64_t id;
  size_t row;
  std::vector<std::pair<int, int>> pairs;
};

// Aligns every animation of `index` that passes the filter of `search` against the target and
// returns them unsorted. See RankByDtw.
absl::StatusOr<std::vector<DtwCandidate>> AlignDtwCandidates(
    const QueryTarget& target, const LabelIndex& index, const SearchOptions& search,
    const DtwRankingOptions& options, storage::Store& store,
    const std::function<bool()>& cancelled) {
  std::vector<std::string> required = search.required_tags;
  std::sort(required.begin(), required.end());
  required.erase(std::unique(required.begin(), required.end()), required.end());
  std::vector<DtwCandidate> candidates;
  for (size_t row = 0; row < index.size(); ++row) {
    const int64_t id = index.id(row);
    if (id == search.exclude_id) continue;
    const std::vector<std::string>& tags = index.tags(row);
    if (!std::includes(tags.begin(), tags.end(), required.begin(), required.end())) continue;
    if (cancelled()) return absl::CancelledError("query cancelled");
    absl::StatusOr<EvolvingGraph> graph = store.GetEvolvingGraph(id, storage::Detail::kSummary);
    if (absl::IsNotFound(graph.status())) continue;  // deleted meanwhile
    GALLOP_RETURN_IF_ERROR(graph.status());
    GALLOP_ASSIGN_OR_RETURN(DtwAlignment a, AlignByDtw(target.graph, *graph, options.mdtw,
                                                       options.cache, options.max_cells));
    candidates.push_back({a.distance, id, row, std::move(a.key_frame_pairs)});
  }
  return candidates;
}

// The DTW part of a result: distance, matches and the spans of the first and last pair.
void FillDtw(const DtwCandidate& hit, absl::Span<const FrameRange> query_frames,
             absl::Span<const FrameRange> target_frames, v1::QueryResult* r) {
  r->set_distance(hit.distance);
  MatchesToProto(hit.pairs, query_frames, target_frames, r->mutable_matches());
  if (!hit.pairs.empty()) {
    FrameRangeToProto(
        {query_frames[hit.pairs.front().first].first, query_frames[hit.pairs.back().first].last},
        r->mutable_query_span());
    FrameRangeToProto({target_frames[hit.pairs.front().second].first,
                       target_frames[hit.pairs.back().second].last},
                      r->mutable_target_span());
  }
}

}  // namespace

absl::StatusOr<DtwAlignment> AlignByDtw(const EvolvingGraph& a, const EvolvingGraph& b, bool mdtw,
                                        GedCache* cache, int64_t max_cells) {
  const std::vector<FrameRange> ra = KeyFrameRanges(a);
  const std::vector<FrameRange> rb = KeyFrameRanges(b);
  const int frames_a = ra.empty() ? 0 : ra.back().last + 1;
  const int frames_b = rb.empty() ? 0 : rb.back().last + 1;
  if (static_cast<int64_t>(frames_a) * frames_b > max_cells) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "DTW over ", frames_a, " x ", frames_b, " frames exceeds the server's limit of ", max_cells,
        " matrix cells; use Smith-Waterman for animations this long"));
  }
  std::vector<Graph> ga, gb;
  for (const KeyFrame& k : a.key_frames) ga.push_back(k.graph);
  for (const KeyFrame& k : b.key_frames) gb.push_back(k.graph);
  const Eigen::MatrixXd key_distance = cache->Matrix(ga, gb);
  const Eigen::MatrixXd frame_distance = FrameDistanceMatrix(key_distance, ra, rb);
  const WarpingPath path = mdtw ? AlignMdtw(frame_distance) : AlignDtw(frame_distance);
  DtwAlignment out;
  if (path.pairs.empty()) return out;
  out.distance = path.cost / static_cast<double>(path.pairs.size());
  std::vector<int> key_of_a(frames_a), key_of_b(frames_b);
  for (size_t k = 0; k < ra.size(); ++k) {
    for (int f = ra[k].first; f <= ra[k].last; ++f) key_of_a[f] = static_cast<int>(k);
  }
  for (size_t k = 0; k < rb.size(); ++k) {
    for (int f = rb[k].first; f <= rb[k].last; ++f) key_of_b[f] = static_cast<int>(k);
  }
  for (const auto& [f, g] : path.pairs) {
    const std::pair<int, int> key{key_of_a[f], key_of_b[g]};
    if (out.key_frame_pairs.empty() || out.key_frame_pairs.back() != key) {
      out.key_frame_pairs.push_back(key);
    }
  }
  return out;
}

void RankBySmithWaterman(const QueryTarget& target, const LabelIndex& index,
                         const ScoringScheme& scoring, int64_t model_version, SearchOptions search,
                         double histogram_weight, v1::QueryResponse* response) {
  search.histogram_weight = histogram_weight;
  search.query_histograms = &target.histograms;
  search.query_frame_rate = target.frame_rate;
  const SearchResult found = index.Search(target.labels, target.self_score, scoring, search);
  response->set_model_version(model_version);
  response->set_candidates(found.candidates);
  for (const SearchHit& hit : found.hits) {
    v1::QueryResult* r = AddResult(index, hit.row, hit.animation_id, response);
    FillSmithWaterman(target.labels, index.LabelsAsInts(hit.row), scoring, target.frames,
                      index.key_frames(hit.row), r);
    // The scan's values rank the results; the traceback reproduces them bit for bit.
    r->set_rho(hit.rho);
    r->set_delta_ab(hit.delta_ab);
    r->set_score(hit.score);
    if (hit.histogram_affinity) r->set_histogram_affinity(*hit.histogram_affinity);
    if (hit.e_value) r->set_e_value(*hit.e_value);
  }
}

absl::Status RankByDtw(const QueryTarget& target, const LabelIndex& index,
                       const SearchOptions& search, const DtwRankingOptions& options,
                       storage::Store& store, const std::function<bool()>& cancelled,
                       v1::QueryResponse* response) {
  GALLOP_ASSIGN_OR_RETURN(std::vector<DtwCandidate> ranked,
                          AlignDtwCandidates(target, index, search, options, store, cancelled));
  const int64_t candidates = static_cast<int64_t>(ranked.size());
  std::sort(ranked.begin(), ranked.end(), [](const DtwCandidate& a, const DtwCandidate& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.id < b.id;
  });
  if (ranked.size() > static_cast<size_t>(search.top_k)) ranked.resize(search.top_k);
  response->set_model_version(0);
  response->set_candidates(candidates);
  for (const DtwCandidate& hit : ranked) {
    FillDtw(hit, target.frames, index.key_frames(hit.row),
            AddResult(index, hit.row, hit.id, response));
  }
  return absl::OkStatus();
}

}  // namespace gallop::server
