#include "server/stored_analysis.h"

#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "core/io/draco_frames.h"
#include "core/status_macros.h"
#include "gallop/v1/gallop.pb.h"
#include "nlohmann/json.hpp"
#include "server/proto_convert.h"

namespace gallop::server {
namespace {

// The stage names of AnalysisStageCallback as the proto's StageTiming names them.
std::string StageName(std::string_view stage) {
  if (stage == "strain (rest pose)") return "strain_rest_pose";
  if (stage == "temporal") return "temporal_segmentation";
  if (stage == "strain (previous pose)") return "strain_previous_pose";
  if (stage == "spatiotemporal") return "spatiotemporal_segmentation";
  if (stage == "graph") return "evolving_graph";
  return std::string(stage);
}

// The options `method` gives an animation uploaded with the options recorded in `json` at
// `frame_rate`.
absl::StatusOr<AnalysisOptions> OptionsUnder(const MethodOptions& method, std::string_view json,
                                             int64_t id, double frame_rate) {
  v1::AnalysisOptions upload;
  GALLOP_RETURN_IF_ERROR(AnalysisOptionsJsonToProto(json, id, &upload));
  absl::StatusOr<AnalysisOptions> options = AnalysisOptionsFromProto(upload, method.analysis);
  if (!options.ok()) {
    return absl::DataLossError(
        absl::StrCat("animation ", id, ": stored options: ", options.status().message()));
  }
  options->frame_rate = frame_rate;
  return options;
}

// Whether options stored as `stored` give the analysis `current` describes. The preset's name is
// a label, not an option: "described" lists every option, so a renamed preset with the same
// options (a database may hold the graphs preset stored as "default") must not redo every stored
// analysis.
bool SameAnalysis(std::string_view stored, const std::string& current) {
  if (stored == current) return true;
  nlohmann::json a = nlohmann::json::parse(stored, nullptr, /*allow_exceptions=*/false);
  nlohmann::json b = nlohmann::json::parse(current, nullptr, /*allow_exceptions=*/false);
  if (!a.is_object() || !b.is_object()) return false;
  a.erase("method");
  b.erase("method");
  return a == b;
}

}  // namespace

absl::StatusOr<AnalysedFrames> AnalyseFrames(absl::Span<const std::string> frames,
                                             const AnalysisOptions& options,
                                             const std::string& source) {
  const absl::Time decode_start = absl::Now();
  GALLOP_ASSIGN_OR_RETURN(const DeformingMesh mesh, DecodeDracoFrames(frames, source));
  return AnalyseDecoded(mesh, options, absl::ToDoubleSeconds(absl::Now() - decode_start));
}

absl::StatusOr<AnalysedFrames> AnalyseDecoded(const DeformingMesh& mesh,
                                              const AnalysisOptions& options,
                                              double decode_seconds) {
  AnalysedFrames out;
  out.timings.push_back({"decode", decode_seconds});
  GALLOP_RETURN_IF_ERROR(ValidateAnalysisOptionsForFrames(options, mesh.num_frames()));
  out.analysis = AnalyzeMesh(mesh, options, [&](std::string_view stage, double ms) {
    out.timings.push_back({StageName(stage), ms / 1000});
  });
  // The M x M dissimilarity matrix is not stored and not needed after segmenting.
  out.analysis.temporal.ds.resize(0, 0);
  return out;
}

storage::AnalysisRecord TakeAnalysisRecord(AnalysedFrames* analysed, const AnalysisOptions& options,
                                           const MethodOptions& method) {
  storage::AnalysisRecord record;
  Analysis& analysis = analysed->analysis;
  record.temporal = std::move(analysis.temporal);
  record.spatiotemporal = std::move(analysis.spatiotemporal);
  record.degenerate_voxels = analysis.degenerate_voxels;
  record.degenerate_triangles = analysis.degenerate_triangles;
  record.options_json = AnalysisOptionsToJson(options, method);
  record.timings = analysed->timings;
  const Eigen::MatrixXd& h = analysis.histograms;
  if (h.size() > 0) {
    record.histogram_bins = static_cast<int>(h.cols());
    record.histograms.reserve(static_cast<size_t>(h.size()));
    for (Eigen::Index r = 0; r < h.rows(); ++r) {
      for (Eigen::Index c = 0; c < h.cols(); ++c) record.histograms.push_back(h(r, c));
    }
  }
  return record;
}

namespace {

// Redoes `row`'s animation when its stored options differ from what `method` gives it. DATA_LOSS
// naming the animation when its own stored data (options or frames) cannot be used; other
// errors are the store's.
absl::Status RedoIfStale(storage::Store* store, const MethodOptions& method,
                         const storage::StoredAnalysisOptions& row, ReanalysisReport* report) {
  GALLOP_ASSIGN_OR_RETURN(const AnalysisOptions options,
                          OptionsUnder(method, row.options_json, row.animation_id, row.frame_rate));
  if (SameAnalysis(row.options_json, AnalysisOptionsToJson(options, method))) {
    return absl::OkStatus();
  }
  GALLOP_ASSIGN_OR_RETURN(const std::vector<std::string> frames,
                          store->GetFrames(row.animation_id));
  const std::string source = absl::StrCat("stored animation ", row.animation_id);
  absl::StatusOr<AnalysedFrames> analysed = AnalyseFrames(frames, options, source);
  if (!analysed.ok()) {
    return absl::DataLossError(
        absl::StrCat("re-analysis of ", source, ": ", analysed.status().message()));
  }
  const storage::AnalysisRecord record = TakeAnalysisRecord(&*analysed, options, method);
  GALLOP_RETURN_IF_ERROR(
      store->ReplaceAnalysis(row.animation_id, record, analysed->analysis.graph));
  report->reanalysed.push_back(row.animation_id);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<ReanalysisReport> ReanalyseStale(storage::Store* store, const MethodOptions& method,
                                                const ReanalysisProgress& progress) {
  ReanalysisReport report;
  GALLOP_ASSIGN_OR_RETURN(const std::vector<storage::StoredAnalysisOptions> stored,
                          store->ListAnalysisOptions());
  const int64_t total = static_cast<int64_t>(stored.size());
  for (const storage::StoredAnalysisOptions& row : stored) {
    ++report.checked;
    absl::Status redone = RedoIfStale(store, method, row, &report);
    if (!redone.ok()) {
      if (redone.code() != absl::StatusCode::kDataLoss) return redone;
      report.failed.push_back(std::move(redone));
    }
    if (progress) progress(report.checked, total);
  }
  return report;
}

}  // namespace gallop::server
