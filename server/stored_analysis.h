// The analysis of Draco frames as the service stores it, shared by ingest and by the
// re-analysis of stored animations when the server's method changed. A stored analysis records
// the method that produced it (AnalysisOptionsToJson), so a server started with another method
// (or a newer build whose default method differs) finds the animations whose graphs would mix
// two methods in one cluster model, and redoes them from the frames it keeps as uploaded.
#ifndef GALLOP_SERVER_STORED_ANALYSIS_H_
#define GALLOP_SERVER_STORED_ANALYSIS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/analysis_pipeline.h"
#include "core/method.h"
#include "storage/store.h"

namespace gallop::server {

// A fresh analysis with the time of each of the server's stages (decode, then the pipeline's,
// named as the proto's StageTiming names them).
struct AnalysedFrames {
  Analysis analysis;
  std::vector<storage::StageTiming> timings;
};

// Decodes `frames`, checks `options` against them and analyses them. The M x M dissimilarity
// matrix is dropped. Errors: the decoder's (INVALID_ARGUMENT naming `source` and the frame) and
// INVALID_ARGUMENT for options the frames cannot take (rest_frame past the end).
absl::StatusOr<AnalysedFrames> AnalyseFrames(absl::Span<const std::string> frames,
                                             const AnalysisOptions& options,
                                             const std::string& source);

// The same for frames already decoded (in `decode_seconds`, reported as the decode stage).
// Errors: INVALID_ARGUMENT for options the frames cannot take, and the analysis' own.
absl::StatusOr<AnalysedFrames> AnalyseDecoded(const DeformingMesh& mesh,
                                              const AnalysisOptions& options,
                                              double decode_seconds);

// Moves the stored parts of `analysed` (temporal and spatio-temporal segments, counts, timings)
// into a record whose options JSON names `options` under `method`; the evolving graph stays in
// analysed->analysis.graph.
storage::AnalysisRecord TakeAnalysisRecord(AnalysedFrames* analysed, const AnalysisOptions& options,
                                           const MethodOptions& method);

struct ReanalysisReport {
  int64_t checked = 0;
  // Ids whose stored analysis was made under another method and has been redone.
  std::vector<int64_t> reanalysed;
  // Animations whose own stored data (options JSON, frames) could not be read, decoded or
  // analysed again, as DATA_LOSS naming the animation; they keep their old analysis and labels.
  std::vector<absl::Status> failed;
};

// Called after each animation with the number checked so far and the total.
using ReanalysisProgress = std::function<void(int64_t done, int64_t total)>;

// Walks every stored animation and redoes (Store::ReplaceAnalysis) each one whose stored
// options JSON differs from what `method` gives for the same upload options: its upload
// options (theta1, theta2, tau_s, min_segment_voxels, rest_frame) are kept, everything else
// comes from `method`. Each replacement is its own transaction, so an interrupted run leaves
// every animation either old or new and the next start finishes the rest. One animation that
// cannot be redone does not stop the others: it is listed in `failed`, so that one damaged row
// costs a log line rather than the whole service. Errors: the store's other than DATA_LOSS.
absl::StatusOr<ReanalysisReport> ReanalyseStale(storage::Store* store, const MethodOptions& method,
                                                const ReanalysisProgress& progress = nullptr);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_STORED_ANALYSIS_H_
