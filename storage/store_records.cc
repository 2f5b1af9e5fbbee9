#include "storage/store_records.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/status_macros.h"
#include "nlohmann/json.hpp"
#include "storage/blob_codec.h"

namespace gallop::storage::internal {

const char* ChangeKindName(ChangeKind kind) {
  switch (kind) {
    case ChangeKind::kInsert:
      return "insert";
    case ChangeKind::kDelete:
      return "delete";
    case ChangeKind::kAnalysis:
      return "analysis";
    case ChangeKind::kMetadata:
      return "metadata";
    case ChangeKind::kModel:
      return "model";
  }
  return "insert";
}

absl::StatusOr<ChangeKind> ParseChangeKind(absl::string_view name) {
  for (ChangeKind kind : {ChangeKind::kInsert, ChangeKind::kDelete, ChangeKind::kAnalysis,
                          ChangeKind::kMetadata, ChangeKind::kModel}) {
    if (name == ChangeKindName(kind)) return kind;
  }
  return absl::DataLossError(absl::StrCat("change log: unknown kind '", name, "'"));
}

absl::Status AnimationNotFound(int64_t id) {
  return absl::NotFoundError(absl::StrCat("animation ", id, " not found"));
}

absl::Status ModelNotFound(int64_t version) {
  return absl::NotFoundError(absl::StrCat("model version ", version, " not found"));
}

bool IsJsonObject(const std::string& text) {
  const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  return !parsed.is_discarded() && parsed.is_object();
}

std::string JsonOrEmptyObject(const std::string& text) { return text.empty() ? "{}" : text; }

std::string TimingsToJson(absl::Span<const StageTiming> timings) {
  nlohmann::json array = nlohmann::json::array();
  for (const StageTiming& t : timings) {
    array.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  }
  // `replace` instead of throwing on a stage name that is not UTF-8.
  return array.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

absl::StatusOr<std::vector<StageTiming>> TimingsFromJson(const std::string& text, int64_t id) {
  const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  auto corrupt = [&] {
    return absl::DataLossError(absl::StrCat("animation ", id, ": stored timings are malformed"));
  };
  if (parsed.is_discarded() || !parsed.is_array()) return corrupt();
  std::vector<StageTiming> timings;
  for (const nlohmann::json& entry : parsed) {
    if (!entry.is_object() || !entry.contains("stage") || !entry.contains("seconds") ||
        !entry["stage"].is_string() || !entry["seconds"].is_number()) {
      return corrupt();
    }
    timings.push_back({entry["stage"].get<std::string>(), entry["seconds"].get<double>()});
  }
  return timings;
}

std::vector<std::string> SortedUnique(std::vector<std::string> values) {
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  return values;
}

// ---- validation (before any SQL runs) ------------------------------------------------------

namespace {

absl::Status ValidateGraph(const Graph& g, absl::string_view what) {
  if (g.kinds.size() != g.sizes.size()) {
    return Invalid(what, ": ", g.kinds.size(), " node kinds but ", g.sizes.size(), " node sizes");
  }
  for (size_t i = 0; i < g.kinds.size(); ++i) {
    if (g.kinds[i] != NodeKind::kRigid && g.kinds[i] != NodeKind::kDeformed) {
      return Invalid(what, ": node ", i, " has unknown kind ", static_cast<int>(g.kinds[i]));
    }
    if (g.sizes[i] < 0) return Invalid(what, ": node ", i, " has size ", g.sizes[i]);
  }
  const int n = g.num_nodes();
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const auto [u, v] = g.edges[e];
    if (u < 0 || u >= v || v >= n) {
      return Invalid(what, ": edge ", e, " (", u, ", ", v, ") is not u < v within ", n, " nodes");
    }
    if (e > 0 && g.edges[e] <= g.edges[e - 1]) {
      return Invalid(what, ": edge ", e, " (", u, ", ", v, ") is not after the previous edge");
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateLabelValues(absl::Span<const int32_t> labels, double self_score,
                                 absl::string_view what) {
  for (size_t k = 0; k < labels.size(); ++k) {
    if (labels[k] < 0) return Invalid(what, ": label ", k, " is ", labels[k]);
  }
  if (!std::isfinite(self_score) || self_score < 0) {
    return Invalid(what, ": self_score ", self_score, " is not a finite number >= 0");
  }
  return absl::OkStatus();
}

namespace {

absl::Status ValidateTags(absl::Span<const std::string> tags) {
  for (size_t i = 0; i < tags.size(); ++i) {
    if (tags[i].empty()) return Invalid("tag ", i, " is empty");
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateAnimationUpdate(const AnimationUpdate& update) {
  if (update.name.has_value() && update.name->empty()) return Invalid("name is empty");
  if (update.tags.has_value()) return ValidateTags(*update.tags);
  return absl::OkStatus();
}

absl::Status ValidateNewAnimation(const NewAnimation& a) {
  if (a.name.empty()) return Invalid("name is empty");
  GALLOP_RETURN_IF_ERROR(ValidateTags(a.tags));
  if (!std::isfinite(a.frame_rate) || a.frame_rate <= 0) {
    return Invalid("frame_rate ", a.frame_rate, " is not a finite number > 0");
  }
  if (a.frames.empty()) return Invalid("no frames");
  if (!a.content_hash.empty() &&
      (a.content_hash.size() != 64 ||
       a.content_hash.find_first_not_of("0123456789abcdef") != std::string::npos)) {
    return Invalid("content_hash '", a.content_hash, "' is not 64 lowercase hex digits");
  }
  if (a.frames.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    return Invalid(a.frames.size(), " frames is too many");
  }
  for (size_t p = 0; p < a.frames.size(); ++p) {
    if (a.frames[p].empty()) return Invalid("frame ", p, " is empty");
  }
  const int num_frames = static_cast<int>(a.frames.size());
  if (a.num_vertices < 0) return Invalid("num_vertices ", a.num_vertices, " is negative");
  if (a.num_triangles < 1) return Invalid("num_triangles ", a.num_triangles, " is not >= 1");
  GALLOP_RETURN_IF_ERROR(
      ValidateAnalysisParts(num_frames, a.num_triangles, a.analysis, a.evolving_graph));

  if (a.labels.has_value()) {
    if (a.model_version <= 0) return Invalid("labels given without a model_version");
    if (a.labels->labels.size() != a.evolving_graph.key_frames.size()) {
      return Invalid(a.labels->labels.size(), " labels for ", a.evolving_graph.key_frames.size(),
                     " key frames");
    }
    GALLOP_RETURN_IF_ERROR(ValidateLabelValues(a.labels->labels, a.labels->self_score, "labels"));
  } else if (a.model_version != 0) {
    return Invalid("model_version ", a.model_version, " given without labels");
  }
  return absl::OkStatus();
}

namespace {

// Histograms are optional; when given, rows of histogram_bins shares for the last 1 to
// frames - 1 frames (how many depends on the method's lag: ComputeStrainHistograms).
absl::Status ValidateHistograms(int num_frames, const AnalysisRecord& analysis) {
  if (analysis.histograms.empty()) return absl::OkStatus();
  const int bins = analysis.histogram_bins;
  if (bins < 1 || bins > 256) return Invalid("histogram_bins ", bins, " is outside [1, 256]");
  const size_t size = analysis.histograms.size();
  if (size % static_cast<size_t>(bins) != 0 ||
      size > static_cast<size_t>(std::max(0, num_frames - 1)) * static_cast<size_t>(bins)) {
    return Invalid(size, " histogram values are not rows of ", bins, " bins for at most ",
                   num_frames - 1, " frames");
  }
  const size_t rows = size / static_cast<size_t>(bins);
  for (size_t i = 0; i < size; ++i) {
    // A share summed triangle by triangle can pass 1 in the last bits.
    const double v = analysis.histograms[i];
    if (!(v >= 0 && v <= 1 + 1e-9)) {
      return Invalid("histogram of frame ", static_cast<size_t>(num_frames) - rows + i / bins,
                     " bin ", i % bins, " is ", v, ", outside [0, 1]");
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateAnalysisParts(int num_frames, int num_triangles,
                                   const AnalysisRecord& analysis,
                                   const EvolvingGraph& evolving_graph) {
  const TemporalSegmentation& t = analysis.temporal;
  if (t.boundaries.empty() || t.boundaries[0] != 0) {
    return Invalid("temporal boundaries must start at frame 0");
  }
  for (size_t k = 0; k < t.boundaries.size(); ++k) {
    if ((k > 0 && t.boundaries[k] <= t.boundaries[k - 1]) || t.boundaries[k] >= num_frames) {
      return Invalid("temporal boundary ", k, " (frame ", t.boundaries[k],
                     ") is not ascending within ", num_frames, " frames");
    }
  }
  if (t.segment_ds.size() != t.boundaries.size()) {
    return Invalid(t.boundaries.size(), " temporal boundaries but ", t.segment_ds.size(),
                   " segment_ds values");
  }

  const auto& segments = analysis.spatiotemporal.segments;
  for (size_t k = 0; k < segments.size(); ++k) {
    const SpatioTemporalSegment& s = segments[k];
    if (s.first_frame < 0 || s.first_frame > s.last_frame || s.last_frame >= num_frames) {
      return Invalid("spatio-temporal segment ", k, " spans frames [", s.first_frame, ", ",
                     s.last_frame, "], outside [0, ", num_frames - 1, "]");
    }
    for (size_t i = 0; i < s.triangles.size(); ++i) {
      if (s.triangles[i] < 0 || s.triangles[i] >= num_triangles ||
          (i > 0 && s.triangles[i] <= s.triangles[i - 1])) {
        return Invalid("spatio-temporal segment ", k, " triangle ", i, " (", s.triangles[i],
                       ") is not ascending within [0, ", num_triangles, ")");
      }
    }
    if (s.deformed_voxels < 0) {
      return Invalid("spatio-temporal segment ", k, " has ", s.deformed_voxels, " voxels");
    }
  }

  const auto& key_frames = evolving_graph.key_frames;
  if (key_frames.empty()) return Invalid("evolving graph has no key frames");
  for (size_t k = 0; k < key_frames.size(); ++k) {
    const KeyFrame& kf = key_frames[k];
    const int expected_first = k == 0 ? 0 : key_frames[k - 1].last_frame + 1;
    if (kf.first_frame != expected_first || kf.last_frame < kf.first_frame ||
        kf.last_frame >= num_frames) {
      return Invalid("key frame ", k, " spans [", kf.first_frame, ", ", kf.last_frame,
                     "]; key frames must partition frames [0, ", num_frames - 1,
                     "] in order, this one starting at ", expected_first);
    }
    const std::string what = absl::StrCat("key frame ", k, " graph");
    GALLOP_RETURN_IF_ERROR(ValidateGraph(kf.graph, what));
    for (size_t i = 0; i < kf.active_segments.size(); ++i) {
      const int32_t s = kf.active_segments[i];
      if (s < 0 || s >= static_cast<int64_t>(segments.size()) ||
          (i > 0 && s <= kf.active_segments[i - 1])) {
        return Invalid("key frame ", k, " active segment ", i, " (", s,
                       ") is not ascending within the ", segments.size(), " segments");
      }
    }
    if (!kf.node_of_triangle.empty()) {
      if (kf.node_of_triangle.size() != static_cast<size_t>(num_triangles)) {
        return Invalid("key frame ", k, " node_of_triangle has ", kf.node_of_triangle.size(),
                       " entries for ", num_triangles, " triangles");
      }
      for (size_t i = 0; i < kf.node_of_triangle.size(); ++i) {
        if (kf.node_of_triangle[i] < 0 || kf.node_of_triangle[i] >= kf.graph.num_nodes()) {
          return Invalid("key frame ", k, " triangle ", i, " maps to node ", kf.node_of_triangle[i],
                         " of ", kf.graph.num_nodes());
        }
      }
    }
  }
  if (key_frames.back().last_frame != num_frames - 1) {
    return Invalid("the last key frame ends at frame ", key_frames.back().last_frame,
                   ", not at the last frame ", num_frames - 1);
  }

  for (size_t i = 0; i < analysis.timings.size(); ++i) {
    const double s = analysis.timings[i].seconds;
    if (!std::isfinite(s) || s < 0) return Invalid("timing ", i, " is ", s, " seconds");
  }
  if (!analysis.options_json.empty() && !IsJsonObject(analysis.options_json)) {
    return Invalid("options_json is not a JSON object");
  }
  GALLOP_RETURN_IF_ERROR(ValidateHistograms(num_frames, analysis));
  return absl::OkStatus();
}

EncodedAnalysis EncodeAnalysis(const AnalysisRecord& analysis, const EvolvingGraph& graph) {
  EncodedAnalysis e;
  e.footprints.reserve(analysis.spatiotemporal.segments.size());
  for (const SpatioTemporalSegment& s : analysis.spatiotemporal.segments) {
    e.footprints.push_back(EncodeAscendingList(s.triangles));
  }
  e.graphs.reserve(graph.key_frames.size());
  e.node_maps.reserve(graph.key_frames.size());
  for (const KeyFrame& kf : graph.key_frames) {
    e.graphs.push_back(EncodeGraph(kf.graph, kf.active_segments));
    e.node_maps.push_back(EncodeIntList(kf.node_of_triangle));
  }
  e.timings_json = TimingsToJson(analysis.timings);
  e.options_json = JsonOrEmptyObject(analysis.options_json);
  if (!analysis.histograms.empty()) {
    const int bins = analysis.histogram_bins;
    e.histograms = EncodeDoubleMatrix(static_cast<int>(analysis.histograms.size() / bins), bins,
                                      analysis.histograms);
  }
  return e;
}

absl::Status ValidateNewModel(const NewModel& model) {
  if (model.trained_on_animations < 0) {
    return Invalid("trained_on_animations ", model.trained_on_animations, " is negative");
  }
  if (!model.metadata_json.empty() && !IsJsonObject(model.metadata_json)) {
    return Invalid("model metadata_json is not a JSON object");
  }
  if (model.keep_versions < 0) {
    return Invalid("keep_versions ", model.keep_versions, " is not 0 (keep all) or >= 1");
  }
  return absl::OkStatus();
}

}  // namespace gallop::storage::internal
