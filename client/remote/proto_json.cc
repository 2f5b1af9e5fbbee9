#include "client/remote/proto_json.h"

#include <variant>

#include "absl/time/time.h"
#include "proto/analysis_option_fields.h"

namespace gallop::client {

using json = nlohmann::ordered_json;

json FrameRangeToJson(const v1::FrameRange& range) {
  return json{{"first", range.first()}, {"last", range.last()}};
}

json MatchedRangeToJson(const v1::MatchedRange& match) {
  return json{{"query", FrameRangeToJson(match.query())},
              {"target", FrameRangeToJson(match.target())},
              {"query_key_frame", match.query_key_frame()},
              {"target_key_frame", match.target_key_frame()}};
}

json SummaryToJson(const v1::AnalysisSummary& s) {
  return json{{"frames", s.frames()},
              {"vertices", s.vertices()},
              {"triangles", s.triangles()},
              {"key_frames", s.key_frames()},
              {"temporal_segments", s.temporal_segments()},
              {"spatiotemporal_segments", s.spatiotemporal_segments()},
              {"deformed_voxels", s.deformed_voxels()},
              {"dropped_components", s.dropped_components()},
              {"dropped_voxels", s.dropped_voxels()},
              {"degenerate_triangles", s.degenerate_triangles()}};
}

double DurationMs(const google::protobuf::Duration& duration) {
  return static_cast<double>(duration.seconds()) * 1e3 + duration.nanos() * 1e-6;
}

std::string FormatTimestamp(const google::protobuf::Timestamp& timestamp) {
  const absl::Time t =
      absl::FromUnixSeconds(timestamp.seconds()) + absl::Nanoseconds(timestamp.nanos());
  return absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", t, absl::UTCTimeZone());
}

json TimingsToJson(const google::protobuf::RepeatedPtrField<v1::StageTiming>& timings) {
  json out = json::array();
  for (const v1::StageTiming& t : timings) {
    out.push_back(json{{"stage", t.stage()}, {"ms", DurationMs(t.elapsed())}});
  }
  return out;
}

json AnimationToJson(const v1::Animation& a) {
  return json{{"id", a.id()},
              {"name", a.name()},
              {"tags", json(std::vector<std::string>(a.tags().begin(), a.tags().end()))},
              {"frame_rate", a.frame_rate()},
              {"content_hash", a.content_hash()},
              {"created_at", FormatTimestamp(a.created_at())},
              {"draco_bytes", a.draco_bytes()},
              {"summary", SummaryToJson(a.summary())}};
}

json AnalysisToJson(const v1::Analysis& a) {
  json options = json::object();
  for (const auto& [spec, field] : AnalysisOptionFields()) {
    std::visit([&options, &spec](const auto& v) { options[spec->key] = v; },
               GetAnalysisOptionField(a.options(), field));
  }
  json temporal = json::array();
  for (const v1::TemporalSegment& s : a.temporal_segments()) {
    temporal.push_back(json{{"frames", FrameRangeToJson(s.frames())}, {"ds", s.ds()}});
  }
  json spatiotemporal = json::array();
  for (const v1::SpatioTemporalSegment& s : a.spatiotemporal_segments()) {
    spatiotemporal.push_back(json{{"frames", FrameRangeToJson(s.frames())},
                                  {"triangle_count", s.triangle_count()},
                                  {"deformed_voxels", s.deformed_voxels()}});
  }
  json key_frames = json::array();
  for (const v1::KeyFrame& k : a.key_frames()) {
    json nodes = json::array();
    for (const v1::GraphNode& n : k.graph().nodes()) {
      nodes.push_back(json{{"kind", n.kind() == v1::NODE_KIND_DEFORMED ? "deformed" : "rigid"},
                           {"triangles", n.triangle_count()}});
    }
    json edges = json::array();
    for (const v1::GraphEdge& e : k.graph().edges()) edges.push_back(json::array({e.u(), e.v()}));
    key_frames.push_back(
        json{{"frames", FrameRangeToJson(k.frames())},
             {"active_segments",
              json(std::vector<int>(k.active_segments().begin(), k.active_segments().end()))},
             {"label", k.label()},
             {"nodes", std::move(nodes)},
             {"edges", std::move(edges)}});
  }
  return json{{"options", std::move(options)},
              {"summary", SummaryToJson(a.summary())},
              {"timings_ms", TimingsToJson(a.timings())},
              {"temporal_threshold", a.temporal_threshold()},
              {"temporal_segments", std::move(temporal)},
              {"spatiotemporal_segments", std::move(spatiotemporal)},
              {"key_frames", std::move(key_frames)},
              {"model_version", a.model_version()}};
}

json QueryResultToJson(const v1::QueryResult& r) {
  json matched = json::array();
  for (const v1::MatchedRange& m : r.matches()) matched.push_back(MatchedRangeToJson(m));
  json j{{"id", r.animation_id()},
         {"name", r.name()},
         {"tags", json(std::vector<std::string>(r.tags().begin(), r.tags().end()))},
         {"rho", r.rho()},
         {"delta_ab", r.delta_ab()},
         {"delta_aa", r.delta_aa()},
         {"delta_bb", r.delta_bb()},
         {"score", r.score()},
         {"distance", r.distance()},
         {"query_span", r.has_query_span() ? FrameRangeToJson(r.query_span()) : json()},
         {"target_span", r.has_target_span() ? FrameRangeToJson(r.target_span()) : json()},
         {"matched_frames", std::move(matched)}};
  if (r.has_histogram_affinity()) j["histogram_affinity"] = r.histogram_affinity();
  if (r.has_e_value()) j["e_value"] = r.e_value();
  return j;
}

std::string ProtoAlignerName(v1::Aligner aligner) {
  switch (aligner) {
    case v1::ALIGNER_DTW:
      return "dtw";
    case v1::ALIGNER_MDTW:
      return "mdtw";
    default:
      return "sw";
  }
}

}  // namespace gallop::client
