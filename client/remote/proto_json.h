// The JSON the remote commands print (--json): gallop.v1 messages as plain JSON objects with
// snake_case names in a fixed order, ids and counts as numbers (not the proto3 JSON mapping's
// strings), frame ranges as {"first", "last"} (as the offline commands print them) and times in
// milliseconds, so scripts read them directly.
#ifndef GALLOP_CLIENT_REMOTE_PROTO_JSON_H_
#define GALLOP_CLIENT_REMOTE_PROTO_JSON_H_

#include <nlohmann/json.hpp>
#include <string>

#include "gallop/v1/gallop.pb.h"
#include "google/protobuf/repeated_ptr_field.h"

namespace gallop::client {

// {"first": f, "last": l}.
nlohmann::ordered_json FrameRangeToJson(const v1::FrameRange& range);
// {"query": range, "target": range, "query_key_frame", "target_key_frame"}.
nlohmann::ordered_json MatchedRangeToJson(const v1::MatchedRange& match);
// Every AnalysisSummary field under its proto name.
nlohmann::ordered_json SummaryToJson(const v1::AnalysisSummary& summary);
// [{"stage": "decode", "ms": 1.2}, ...]: each stage's wall time, in the order they ran.
nlohmann::ordered_json TimingsToJson(
    const google::protobuf::RepeatedPtrField<v1::StageTiming>& timings);
// id, name, tags, frame_rate, content_hash, created_at (RFC 3339, UTC), draco_bytes, summary.
nlohmann::ordered_json AnimationToJson(const v1::Animation& animation);
// options (every option gallop.v1.AnalysisOptions has a field for, by key, in the option
// table's order: proto/analysis_option_fields.h), summary, timings_ms, temporal_threshold,
// temporal_segments, spatiotemporal_segments, key_frames (frames, active_segments, label, nodes
// [{kind, triangles}], edges [[u, v]]), model_version.
nlohmann::ordered_json AnalysisToJson(const v1::Analysis& analysis);
// id, name, tags, rho, delta_ab, delta_aa, delta_bb, distance, query_span, target_span (null
// when unset), matched_frames (MatchedRangeToJson per aligned pair).
nlohmann::ordered_json QueryResultToJson(const v1::QueryResult& result);
// "sw", "dtw" or "mdtw" (ALIGNER_UNSPECIFIED reads as Smith-Waterman, as the server does).
std::string ProtoAlignerName(v1::Aligner aligner);
// Milliseconds of a Duration.
double DurationMs(const google::protobuf::Duration& duration);
// "2024-05-01T12:00:00Z".
std::string FormatTimestamp(const google::protobuf::Timestamp& timestamp);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_PROTO_JSON_H_
