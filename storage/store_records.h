// Internal to storage/: what every Store backend checks and encodes the same way before any SQL
// runs (the rules store.h lists for NewAnimation and the other records), so both backends
// accept and reject exactly the same input with the same messages.
#ifndef GALLOP_STORAGE_STORE_RECORDS_H_
#define GALLOP_STORAGE_STORE_RECORDS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "storage/store.h"

namespace gallop::storage::internal {

// ListRequest::page_size upper bound and the most required tags one list may name.
inline constexpr int kMaxPageSize = 10000;
inline constexpr int kMaxRequiredTags = 64;

// Column list shared by every read of an animation row; ReadAnimationRow() follows its order.
inline constexpr char kAnimationColumns[] =
    "id, name, frame_rate, num_frames, num_vertices, num_triangles, num_key_frames, "
    "num_temporal_segments, num_spatiotemporal_segments, content_hash, draco_bytes, "
    "created_at_us";

// Every table of the schema, as Store::CountRows names them.
inline constexpr const char* kTables[] = {
    "animations",        "animation_tags",          "frames",     "analyses",
    "temporal_segments", "spatiotemporal_segments", "key_frames", "models",
    "label_sequences",   "strain_histograms",       "changes",
};

template <typename... Parts>
absl::Status Invalid(const Parts&... parts) {
  return absl::InvalidArgumentError(absl::StrCat(parts...));
}
// The `kind` column of the change log: "insert", "delete", "analysis", "metadata", "model".
const char* ChangeKindName(ChangeKind kind);
// DATA_LOSS for a stored kind this build does not know.
absl::StatusOr<ChangeKind> ParseChangeKind(absl::string_view name);

absl::Status AnimationNotFound(int64_t id);
absl::Status ModelNotFound(int64_t version);

bool IsJsonObject(const std::string& text);
// `text`, or "{}" when it is empty.
std::string JsonOrEmptyObject(const std::string& text);
std::string TimingsToJson(absl::Span<const StageTiming> timings);
// DATA_LOSS naming animation `id` when `text` is not what TimingsToJson writes.
absl::StatusOr<std::vector<StageTiming>> TimingsFromJson(const std::string& text, int64_t id);

inline int64_t ToMicros(absl::Time t) { return absl::ToUnixMicros(t); }
inline absl::Time FromMicros(int64_t us) { return absl::FromUnixMicros(us); }
std::vector<std::string> SortedUnique(std::vector<std::string> values);

absl::Status ValidateLabelValues(absl::Span<const int32_t> labels, double self_score,
                                 absl::string_view what);
absl::Status ValidateNewAnimation(const NewAnimation& a);
// The name and tag rules of NewAnimation for the fields `update` sets.
absl::Status ValidateAnimationUpdate(const AnimationUpdate& update);
// The analysis and evolving graph of an animation of `num_frames` frames over `num_triangles`
// triangles (the rules NewAnimation lists).
absl::Status ValidateAnalysisParts(int num_frames, int num_triangles,
                                   const AnalysisRecord& analysis,
                                   const EvolvingGraph& evolving_graph);
// The keep_versions, trained_on_animations and metadata_json rules of NewModel.
absl::Status ValidateNewModel(const NewModel& model);

// The per-triangle and JSON columns of an analysis, encoded before a connection is taken.
struct EncodedAnalysis {
  std::vector<std::string> footprints;  // per spatio-temporal segment
  std::vector<std::string> graphs;      // per key frame
  std::vector<std::string> node_maps;   // per key frame
  std::string timings_json;
  std::string options_json;
  std::string histograms;  // empty when the analysis has none
};
EncodedAnalysis EncodeAnalysis(const AnalysisRecord& analysis, const EvolvingGraph& graph);

}  // namespace gallop::storage::internal

#endif  // GALLOP_STORAGE_STORE_RECORDS_H_
