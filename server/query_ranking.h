// Ranking of the Query RPC, kept outside the service class as route_guide keeps its logic: given
// a resolved target, rank the corpus by Smith-Waterman over the label index or by DTW/mDTW over
// the stored evolving graphs, and write the results into the response. Also the DTW alignment
// Compare shares.
#ifndef GALLOP_SERVER_QUERY_RANKING_H_
#define GALLOP_SERVER_QUERY_RANKING_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/analysis/evolving_graph.h"
#include "core/similarity/alignment.h"
#include "core/similarity/graph_edit_distance.h"
#include "gallop/v1/gallop.pb.h"
#include "server/label_index.h"
#include "storage/store.h"

namespace gallop::server {

// DTW or mDTW (thesis section 5.6.2) of two evolving graphs: the key-frame edit distances
// spread to a frame-by-frame matrix (each frame stands for its key frame), aligned, and the
// frame path read back as the key-frame pairs it passes through.
struct DtwAlignment {
  // Accumulated distance along the path divided by the path length (in frames).
  double distance = 0;
  std::vector<std::pair<int, int>> key_frame_pairs;
};

// RESOURCE_EXHAUSTED when the frame matrix would exceed `max_cells`. `cache` holds the key-frame
// edit distances.
absl::StatusOr<DtwAlignment> AlignByDtw(const EvolvingGraph& a, const EvolvingGraph& b, bool mdtw,
                                        GedCache* cache, int64_t max_cells);

// A query's target as the ranking sees it.
struct QueryTarget {
  // Smith-Waterman: the labels of its key frames under the serving model and their self-score.
  std::vector<int> labels;
  double self_score = 0;
  // DTW/mDTW: its evolving graph (summary detail).
  EvolvingGraph graph;
  // The frames each key frame stands for, the strain histograms and the frame rate.
  std::vector<FrameRange> frames;
  Eigen::MatrixXd histograms;
  double frame_rate = 0;
};

// Smith-Waterman ranking: the index's scan under `search` (with `histogram_weight` and the
// target's histograms), then each hit's alignment traced back for its matches and spans. Sets
// the response's results, candidates and model_version (`model_version`, the index's model).
void RankBySmithWaterman(const QueryTarget& target, const LabelIndex& index,
                         const ScoringScheme& scoring, int64_t model_version, SearchOptions search,
                         double histogram_weight, v1::QueryResponse* response);

struct DtwRankingOptions {
  // mDTW instead of DTW.
  bool mdtw = false;
  // Key-frame edit distances, shared across calls; not null.
  GedCache* cache = nullptr;
  // See AlignByDtw.
  int64_t max_cells = 0;
};

// DTW/mDTW ranking: every animation of `index` that passes the tag filter and exclusion of
// `search` is aligned against the target's graph (read from `store`; animations deleted meanwhile
// are skipped), and the search.top_k nearest (ties by ascending id) become the results. Sets the
// response's results, candidates and model_version (0: no model is involved). CANCELLED once
// `cancelled` says so between candidates; the store's and AlignByDtw's errors.
absl::Status RankByDtw(const QueryTarget& target, const LabelIndex& index,
                       const SearchOptions& search, const DtwRankingOptions& options,
                       storage::Store& store, const std::function<bool()>& cancelled,
                       v1::QueryResponse* response);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_QUERY_RANKING_H_
