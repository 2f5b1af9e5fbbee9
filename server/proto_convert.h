// Conversions between the gallop.v1 messages and the core/ and storage/ values, with the input
// validation the proto documents (ranges, lengths): every check of a request field happens
// here, once, and names the field. Nothing else in the server builds or reads proto fields
// beyond plain copies.
#ifndef GALLOP_SERVER_PROTO_CONVERT_H_
#define GALLOP_SERVER_PROTO_CONVERT_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "core/analysis_pipeline.h"
#include "core/method.h"
#include "core/similarity/alignment.h"
#include "gallop/v1/gallop.pb.h"
#include "server/model_manager.h"
#include "storage/store.h"

namespace gallop::server {

// INVALID_ARGUMENT "<field> <problem>" with the reason INVALID_FIELD and `field` as the
// BadRequest field violation: how every check of a request field reports.
absl::Status InvalidField(absl::string_view field, absl::string_view problem);

// An upload header after validation.
struct UploadHeader {
  std::string name;
  // Sorted, duplicates removed.
  std::vector<std::string> tags;
  double frame_rate = 0;
  // The server's analysis options with the header's fields applied.
  AnalysisOptions options;
};

// Validates `header` as gallop.proto documents AnimationHeader: name 1..256 bytes (only when
// `require_name`; a query upload's name is ignored), at most 32 distinct tags of 1..64 bytes,
// frame_rate finite and > 0, options in range (rest_frame is checked against the frame count
// later, by ValidateAnalysisOptionsForFrames). INVALID_ARGUMENT naming the field. `base`
// supplies every option the header leaves unset (the server's method preset).
absl::StatusOr<UploadHeader> UploadHeaderFromProto(const v1::AnimationHeader& header,
                                                   bool require_name,
                                                   const AnalysisOptions& base = {});

// `base` with every set field of `options` applied; INVALID_ARGUMENT naming the field for a
// value outside its range. The proto's options are the entries of the option table
// (core/option_table.h) whose key is the name of a gallop.v1.AnalysisOptions field
// (proto/analysis_option_fields.h); this and the three conversions below loop over them.
absl::StatusOr<AnalysisOptions> AnalysisOptionsFromProto(const v1::AnalysisOptions& options,
                                                         const AnalysisOptions& base = {});
// ValidateAnalysisOptions(options, frames) with its OUT_OF_RANGE reported as INVALID_ARGUMENT
// (an out-of-range option is a bad request here).
absl::Status ValidateAnalysisOptionsForFrames(const AnalysisOptions& options, int frames);
// Every effective option the proto has a field for.
void AnalysisOptionsToProto(const AnalysisOptions& options, v1::AnalysisOptions* out);
// The effective options as the JSON object stored with the analysis: the proto's options by key
// (theta1, theta2, tau_s, min_segment_voxels, rest_frame), method (the server's preset name) and
// described (DescribeMethod of that preset with `options` as its analysis part: every option,
// so a stored analysis says exactly what produced it).
std::string AnalysisOptionsToJson(const AnalysisOptions& options, const MethodOptions& method);
// The proto fields present in stored options JSON; DATA_LOSS naming `id` when it is malformed.
absl::Status AnalysisOptionsJsonToProto(std::string_view json, int64_t id,
                                        v1::AnalysisOptions* out);

// Summary of a fresh analysis.
void SummaryToProto(const Analysis& analysis, v1::AnalysisSummary* out);
// Summary of a stored animation: the record's counts, plus the voxel and degeneracy counts when
// `analysis` is given (null leaves them 0; listings do not read analyses).
void SummaryToProto(const storage::AnimationRecord& record, const storage::AnalysisRecord* analysis,
                    v1::AnalysisSummary* out);

void TimingsToProto(absl::Span<const storage::StageTiming> timings,
                    google::protobuf::RepeatedPtrField<v1::StageTiming>* out);
void TimeToProto(absl::Time time, google::protobuf::Timestamp* out);
void FrameRangeToProto(const FrameRange& range, v1::FrameRange* out);

// Animation metadata; `analysis` as for SummaryToProto.
void AnimationToProto(const storage::AnimationRecord& record,
                      const storage::AnalysisRecord* analysis, v1::Animation* out);

// The full stored analysis. `labels` holds one label per key frame under `model_version`, or is
// empty (labels -1, model_version 0). Footprints and per-triangle nodes only when asked for.
void AnalysisToProto(const storage::AnimationRecord& record,
                     const storage::AnalysisRecord& analysis, const EvolvingGraph& graph,
                     absl::Span<const uint8_t> labels, int64_t model_version,
                     bool include_footprints, bool include_node_of_triangle, v1::Analysis* out);

// One MatchedRange per matched key-frame pair (i of the query / first, j of the target /
// second), in order, with the frame ranges those key frames stand for.
void MatchesToProto(absl::Span<const std::pair<int, int>> pairs,
                    absl::Span<const FrameRange> query_key_frames,
                    absl::Span<const FrameRange> target_key_frames,
                    google::protobuf::RepeatedPtrField<v1::MatchedRange>* out);

// TrainModelRequest with its 0 / unset fields taken from `defaults` (the server method's
// parameters); INVALID_ARGUMENT naming the field when out of range.
absl::StatusOr<TrainParams> TrainParamsFromProto(const v1::TrainModelRequest& request,
                                                 const TrainParams& defaults);
v1::TrainModelProgress::Stage StageToProto(TrainStage stage);
// `corpus_animations` is the stored animation count now.
void ModelToProto(const ModelInfo& info, int64_t corpus_animations, v1::Model* out);

// An UpdateAnimationRequest after validation.
struct UpdateAnimationCall {
  int64_t id = 0;
  storage::AnimationUpdate update;
};
// Validates `request` as gallop.proto documents UpdateAnimationRequest: animation.id > 0, a
// non-empty update_mask of the paths "name" and "tags", the named fields within the limits of
// an upload header (tags sorted, duplicates removed). INVALID_ARGUMENT naming the field at
// fault ("update_mask.paths[1]", "animation.name", ...).
absl::StatusOr<UpdateAnimationCall> UpdateFromProto(const v1::UpdateAnimationRequest& request);

// The required_tags of a Query or ListAnimations request, sorted and without duplicates: each
// 1..64 bytes of displayable text (server/text_rules.h), at most 64 distinct. INVALID_ARGUMENT
// naming `field` and the index at fault.
absl::StatusOr<std::vector<std::string>> RequiredTagsFromProto(
    absl::string_view field, const google::protobuf::RepeatedPtrField<std::string>& tags);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_PROTO_CONVERT_H_
