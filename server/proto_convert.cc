#include "server/proto_convert.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <variant>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/analysis/strain_histograms.h"
#include "core/option_table.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "nlohmann/json.hpp"
#include "proto/analysis_option_fields.h"
#include "server/text_rules.h"

namespace gallop::server {
namespace {

constexpr size_t kMaxNameBytes = 256;
constexpr size_t kMaxTagBytes = 64;
constexpr size_t kMaxTags = 32;
// Tags a Query or ListAnimations may require (the store's own limit on a listing).
constexpr size_t kMaxRequiredTags = 64;

// At most `max_count` distinct display texts of 1..kMaxTagBytes bytes, sorted and without
// duplicates. INVALID_ARGUMENT naming `field` (and the index at fault).
absl::StatusOr<std::vector<std::string>> DistinctTags(
    absl::string_view field, const google::protobuf::RepeatedPtrField<std::string>& tags,
    size_t max_count) {
  std::vector<std::string> out;
  for (int i = 0; i < tags.size(); ++i) {
    GALLOP_RETURN_IF_ERROR(
        CheckDisplayText(absl::StrCat(field, "[", i, "]"), tags[i], kMaxTagBytes));
    out.push_back(tags[i]);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (out.size() > max_count) {
    return InvalidField(
        field, absl::StrCat("holds ", out.size(), " distinct tags, expected at most ", max_count));
  }
  return out;
}

// The tags of an animation (kMaxTags at most).
absl::StatusOr<std::vector<std::string>> TagsFromProto(
    absl::string_view field, const google::protobuf::RepeatedPtrField<std::string>& tags) {
  return DistinctTags(field, tags, kMaxTags);
}

// `status` naming `field` as at fault (reason INVALID_FIELD) unless it names a field already;
// OK stays OK.
absl::Status AtField(absl::Status status, absl::string_view field) {
  if (status.ok() || !StatusFields(status).empty()) return status;
  return WithField(WithReason(std::move(status), "INVALID_FIELD"), field);
}

}  // namespace

absl::Status InvalidField(absl::string_view field, absl::string_view problem) {
  return AtField(absl::InvalidArgumentError(absl::StrCat(field, " ", problem)), field);
}

absl::StatusOr<AnalysisOptions> AnalysisOptionsFromProto(const v1::AnalysisOptions& options,
                                                         const AnalysisOptions& base) {
  MethodOptions method;
  method.analysis = base;
  const google::protobuf::Reflection* reflection = options.GetReflection();
  for (const auto& [spec, field] : AnalysisOptionFields()) {
    if (!reflection->HasField(options, field)) continue;
    const OptionValue value = GetAnalysisOptionField(options, field);
    const std::string name = absl::StrCat("options.", spec->key);
    if (!OptionInRange(*spec, value)) {
      return InvalidField(name, absl::StrCat("is ", FormatOptionValue(value), ", expected ",
                                             OptionExpectation(*spec)));
    }
    if (const std::string expected = spec->set(value, &method); !expected.empty()) {
      return InvalidField(name,
                          absl::StrCat("is ", FormatOptionValue(value), ", expected ", expected));
    }
  }
  return method.analysis;
}

absl::Status ValidateAnalysisOptionsForFrames(const AnalysisOptions& options, int frames) {
  if (options.strain.rest_frame >= frames) {
    return InvalidField("options.rest_frame",
                        absl::StrCat("is ", options.strain.rest_frame,
                                     ", expected a frame index in [0, ", frames, ")"));
  }
  absl::Status status = ValidateAnalysisOptions(options, frames);
  if (absl::IsOutOfRange(status)) return absl::InvalidArgumentError(status.message());
  return status;
}

absl::StatusOr<UploadHeader> UploadHeaderFromProto(const v1::AnimationHeader& header,
                                                   bool require_name, const AnalysisOptions& base) {
  UploadHeader out;
  if (require_name) {
    GALLOP_RETURN_IF_ERROR(CheckDisplayText("header.name", header.name(), kMaxNameBytes));
    out.name = header.name();
  }
  GALLOP_ASSIGN_OR_RETURN(out.tags, TagsFromProto("header.tags", header.tags()));
  if (!(std::isfinite(header.frame_rate()) && header.frame_rate() > 0)) {
    return InvalidField("header.frame_rate",
                        absl::StrCat("is ", header.frame_rate(), ", expected a finite number > 0"));
  }
  out.frame_rate = header.frame_rate();
  absl::StatusOr<AnalysisOptions> options = AnalysisOptionsFromProto(header.options(), base);
  if (!options.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("header.", options.status().message()));
  }
  out.options = *std::move(options);
  out.options.frame_rate = out.frame_rate;
  return out;
}

void AnalysisOptionsToProto(const AnalysisOptions& options, v1::AnalysisOptions* out) {
  MethodOptions method;
  method.analysis = options;
  for (const auto& [spec, field] : AnalysisOptionFields())
    SetAnalysisOptionField(spec->get(method), field, out);
}

std::string AnalysisOptionsToJson(const AnalysisOptions& options, const MethodOptions& method) {
  nlohmann::ordered_json j;
  MethodOptions effective = method;
  effective.analysis = options;
  for (const auto& [spec, field] : AnalysisOptionFields()) {
    std::visit([&](const auto& value) { j[spec->key] = value; }, spec->get(effective));
  }
  j["method"] = method.name;
  j["described"] = DescribeMethod(effective);
  // The rows' meaning changed once under the same options (kStrainHistogramsVersion): stored
  // histograms of another version are redone like any other method change.
  if (options.compute_histograms) j["histograms_version"] = kStrainHistogramsVersion;
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

absl::Status AnalysisOptionsJsonToProto(std::string_view json, int64_t id,
                                        v1::AnalysisOptions* out) {
  const nlohmann::json j = nlohmann::json::parse(json.empty() ? std::string_view("{}") : json,
                                                 nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    return absl::DataLossError(absl::StrCat("animation ", id, ": stored options are malformed"));
  }
  for (const auto& [spec, field] : AnalysisOptionFields()) {
    const auto it = j.find(spec->key);
    if (it == j.end() || !it->is_number()) continue;
    if (it->is_number_integer()) {
      SetAnalysisOptionField(it->get<int64_t>(), field, out);
    } else {
      SetAnalysisOptionField(it->get<double>(), field, out);
    }
  }
  return absl::OkStatus();
}

void SummaryToProto(const Analysis& analysis, v1::AnalysisSummary* out) {
  out->set_frames(analysis.frames);
  out->set_vertices(analysis.vertices);
  out->set_triangles(analysis.triangles);
  out->set_key_frames(static_cast<int32_t>(analysis.graph.key_frames.size()));
  out->set_temporal_segments(analysis.temporal.num_segments());
  out->set_spatiotemporal_segments(static_cast<int32_t>(analysis.spatiotemporal.segments.size()));
  out->set_deformed_voxels(analysis.spatiotemporal.deformed_voxels);
  out->set_dropped_components(analysis.spatiotemporal.dropped_components);
  out->set_dropped_voxels(analysis.spatiotemporal.dropped_voxels);
  out->set_degenerate_triangles(analysis.degenerate_triangles);
}

void SummaryToProto(const storage::AnimationRecord& record, const storage::AnalysisRecord* analysis,
                    v1::AnalysisSummary* out) {
  out->set_frames(record.num_frames);
  out->set_vertices(record.num_vertices);
  out->set_triangles(record.num_triangles);
  out->set_key_frames(record.num_key_frames);
  out->set_temporal_segments(record.num_temporal_segments);
  out->set_spatiotemporal_segments(record.num_spatiotemporal_segments);
  if (analysis != nullptr) {
    out->set_deformed_voxels(analysis->spatiotemporal.deformed_voxels);
    out->set_dropped_components(analysis->spatiotemporal.dropped_components);
    out->set_dropped_voxels(analysis->spatiotemporal.dropped_voxels);
    out->set_degenerate_triangles(analysis->degenerate_triangles);
  }
}

void TimingsToProto(absl::Span<const storage::StageTiming> timings,
                    google::protobuf::RepeatedPtrField<v1::StageTiming>* out) {
  for (const storage::StageTiming& t : timings) {
    v1::StageTiming* p = out->Add();
    p->set_stage(t.stage);
    const int64_t nanos = static_cast<int64_t>(std::llround(t.seconds * 1e9));
    p->mutable_elapsed()->set_seconds(nanos / 1000000000);
    p->mutable_elapsed()->set_nanos(static_cast<int32_t>(nanos % 1000000000));
  }
}

void TimeToProto(absl::Time time, google::protobuf::Timestamp* out) {
  const int64_t micros = absl::ToUnixMicros(time);
  int64_t seconds = micros / 1000000;
  int64_t rest = micros % 1000000;
  if (rest < 0) {
    rest += 1000000;
    --seconds;
  }
  out->set_seconds(seconds);
  out->set_nanos(static_cast<int32_t>(rest * 1000));
}

void FrameRangeToProto(const FrameRange& range, v1::FrameRange* out) {
  out->set_first(range.first);
  out->set_last(range.last);
}

void AnimationToProto(const storage::AnimationRecord& record,
                      const storage::AnalysisRecord* analysis, v1::Animation* out) {
  out->set_id(record.id);
  out->set_name(record.name);
  for (const std::string& tag : record.tags) out->add_tags(tag);
  out->set_frame_rate(record.frame_rate);
  out->set_content_hash(record.content_hash);
  TimeToProto(record.created_at, out->mutable_created_at());
  out->set_draco_bytes(record.draco_bytes);
  SummaryToProto(record, analysis, out->mutable_summary());
}

void AnalysisToProto(const storage::AnimationRecord& record,
                     const storage::AnalysisRecord& analysis, const EvolvingGraph& graph,
                     absl::Span<const uint8_t> labels, int64_t model_version,
                     bool include_footprints, bool include_node_of_triangle, v1::Analysis* out) {
  out->set_animation_id(record.id);
  // A stored options document this build cannot read leaves the echo empty; the analysis
  // itself is still served.
  AnalysisOptionsJsonToProto(analysis.options_json, record.id, out->mutable_options())
      .IgnoreError();
  SummaryToProto(record, &analysis, out->mutable_summary());
  TimingsToProto(analysis.timings, out->mutable_timings());
  out->set_temporal_threshold(analysis.temporal.threshold);
  const std::vector<int>& bounds = analysis.temporal.boundaries;
  for (size_t k = 0; k < bounds.size(); ++k) {
    v1::TemporalSegment* s = out->add_temporal_segments();
    s->mutable_frames()->set_first(bounds[k]);
    s->mutable_frames()->set_last(k + 1 < bounds.size() ? bounds[k + 1] - 1
                                                        : record.num_frames - 1);
    if (k < analysis.temporal.segment_ds.size()) s->set_ds(analysis.temporal.segment_ds[k]);
  }
  for (const SpatioTemporalSegment& seg : analysis.spatiotemporal.segments) {
    v1::SpatioTemporalSegment* s = out->add_spatiotemporal_segments();
    s->mutable_frames()->set_first(seg.first_frame);
    s->mutable_frames()->set_last(seg.last_frame);
    if (include_footprints) {
      s->mutable_triangles()->Add(seg.triangles.begin(), seg.triangles.end());
    }
    s->set_triangle_count(static_cast<int32_t>(seg.triangles.size()));
    s->set_deformed_voxels(seg.deformed_voxels);
  }
  const bool labelled = !labels.empty() && labels.size() == graph.key_frames.size();
  for (size_t k = 0; k < graph.key_frames.size(); ++k) {
    const KeyFrame& key = graph.key_frames[k];
    v1::KeyFrame* p = out->add_key_frames();
    p->mutable_frames()->set_first(key.first_frame);
    p->mutable_frames()->set_last(key.last_frame);
    p->mutable_active_segments()->Add(key.active_segments.begin(), key.active_segments.end());
    v1::Graph* g = p->mutable_graph();
    for (int n = 0; n < key.graph.num_nodes(); ++n) {
      v1::GraphNode* node = g->add_nodes();
      node->set_kind(key.graph.kinds[n] == NodeKind::kDeformed ? v1::NODE_KIND_DEFORMED
                                                               : v1::NODE_KIND_RIGID);
      node->set_triangle_count(key.graph.sizes[n]);
    }
    for (const auto& [u, v] : key.graph.edges) {
      v1::GraphEdge* e = g->add_edges();
      e->set_u(u);
      e->set_v(v);
    }
    if (include_node_of_triangle) {
      p->mutable_node_of_triangle()->Add(key.node_of_triangle.begin(), key.node_of_triangle.end());
    }
    p->set_label(labelled ? labels[k] : -1);
  }
  out->set_model_version(labelled ? model_version : 0);
}

void MatchesToProto(absl::Span<const std::pair<int, int>> pairs,
                    absl::Span<const FrameRange> query_key_frames,
                    absl::Span<const FrameRange> target_key_frames,
                    google::protobuf::RepeatedPtrField<v1::MatchedRange>* out) {
  for (const auto& [i, j] : pairs) {
    v1::MatchedRange* m = out->Add();
    FrameRangeToProto(query_key_frames[i], m->mutable_query());
    FrameRangeToProto(target_key_frames[j], m->mutable_target());
    m->set_query_key_frame(i);
    m->set_target_key_frame(j);
  }
}

absl::StatusOr<TrainParams> TrainParamsFromProto(const v1::TrainModelRequest& request,
                                                 const TrainParams& defaults) {
  TrainParams params = defaults;
  if (request.num_clusters() != 0) params.num_clusters = request.num_clusters();
  if (request.has_pca_variance()) params.pca_variance = request.pca_variance();
  if (request.max_prototypes() != 0) params.max_prototypes = request.max_prototypes();
  if (request.has_seed()) params.seed = request.seed();
  absl::Status status = ValidateTrainParams(params);
  if (!status.ok()) return status;
  return params;
}

v1::TrainModelProgress::Stage StageToProto(TrainStage stage) {
  switch (stage) {
    case TrainStage::kLoading:
      return v1::TrainModelProgress::STAGE_LOADING;
    case TrainStage::kPrototypes:
      return v1::TrainModelProgress::STAGE_PROTOTYPES;
    case TrainStage::kEmbedding:
      return v1::TrainModelProgress::STAGE_EMBEDDING;
    case TrainStage::kPca:
      return v1::TrainModelProgress::STAGE_PCA;
    case TrainStage::kClustering:
      return v1::TrainModelProgress::STAGE_CLUSTERING;
    case TrainStage::kLabelling:
      return v1::TrainModelProgress::STAGE_LABELLING;
    case TrainStage::kStoring:
      return v1::TrainModelProgress::STAGE_STORING;
    case TrainStage::kDone:
      return v1::TrainModelProgress::STAGE_DONE;
  }
  return v1::TrainModelProgress::STAGE_UNSPECIFIED;
}

void ModelToProto(const ModelInfo& info, int64_t corpus_animations, v1::Model* out) {
  out->set_version(info.version);
  TimeToProto(info.trained_at, out->mutable_trained_at());
  out->set_trained_on_animations(info.trained_on_animations);
  out->set_trained_on_graphs(info.trained_on_graphs);
  out->set_num_clusters(info.num_clusters);
  for (size_t k = 0; k < info.cluster_graphs.size(); ++k) {
    v1::Cluster* c = out->add_clusters();
    c->set_label(static_cast<int32_t>(k));
    c->set_graph_count(info.cluster_graphs[k]);
  }
  out->set_num_prototypes(info.num_prototypes);
  out->set_pca_components(info.pca_components);
  // The variance the kept components explain (the request's pca_variance is the floor).
  out->set_pca_variance(info.explained_variance);
  out->set_seed(info.params.seed);
  out->set_gap_cost(info.gap_cost);
  out->set_corpus_animations(corpus_animations);
}

absl::StatusOr<UpdateAnimationCall> UpdateFromProto(const v1::UpdateAnimationRequest& request) {
  UpdateAnimationCall call;
  call.id = request.animation().id();
  if (call.id <= 0) {
    return InvalidField("animation.id",
                        absl::StrCat("is ", call.id, ", expected a positive animation id"));
  }
  const auto& paths = request.update_mask().paths();
  if (paths.empty()) {
    return InvalidField("update_mask", "is empty; name the fields to change (\"name\", \"tags\")");
  }
  for (int i = 0; i < paths.size(); ++i) {
    if (paths[i] == "name") {
      GALLOP_RETURN_IF_ERROR(
          AtField(CheckDisplayText("animation.name", request.animation().name(), kMaxNameBytes),
                  "animation.name"));
      call.update.name = request.animation().name();
    } else if (paths[i] == "tags") {
      absl::StatusOr<std::vector<std::string>> tags =
          TagsFromProto("animation.tags", request.animation().tags());
      GALLOP_RETURN_IF_ERROR(AtField(tags.status(), "animation.tags"));
      call.update.tags = *std::move(tags);
    } else {
      return InvalidField(absl::StrCat("update_mask.paths[", i, "]"),
                          absl::StrCat("is '", paths[i].substr(0, 64),
                                       "', expected \"name\" or \"tags\" (the fields "
                                       "UpdateAnimation can change)"));
    }
  }
  return call;
}

absl::StatusOr<std::vector<std::string>> RequiredTagsFromProto(
    absl::string_view field, const google::protobuf::RepeatedPtrField<std::string>& tags) {
  return DistinctTags(field, tags, kMaxRequiredTags);
}

}  // namespace gallop::server
