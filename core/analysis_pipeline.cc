#include "core/analysis_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/mesh_topology.h"
#include "core/method_options.h"
#include "core/option_table.h"
#include "core/timing.h"

namespace gallop {
absl::Status ValidateAnalysisOptions(const AnalysisOptions& options, int num_frames) {
  if (options.strain.rest_frame >= num_frames) {
    return absl::OutOfRangeError(absl::StrCat("rest_frame = ", options.strain.rest_frame,
                                              " is outside [0, ", num_frames - 1, "] for ",
                                              num_frames, " frames"));
  }
  MethodOptions method;
  method.analysis = options;
  if (const std::string error = OptionGroupError(method, OptionGroup::kAnalysis); !error.empty()) {
    return absl::OutOfRangeError(error);
  }
  if (options.compute_histograms) {
    if (absl::Status s = ValidateStrainHistogramOptions(options.histograms); !s.ok()) {
      return absl::OutOfRangeError(s.message());
    }
  }
  return absl::OkStatus();
}

Analysis AnalyzeMesh(const DeformingMesh& mesh, const AnalysisOptions& options,
                     const AnalysisStageCallback& on_stage_done) {
  auto report = [&](std::string_view stage, double ms) {
    if (on_stage_done) on_stage_done(stage, ms);
  };

  Analysis analysis;
  analysis.frames = mesh.num_frames();
  analysis.triangles = mesh.num_triangles();
  analysis.vertices = mesh.num_vertices();
  analysis.options = options;

  StrainOptions rest_options = options.strain;
  if (options.strain.auto_smoothing_noise > 0) {
    // Chosen once for both fields (the choice does not depend on the reference pose).
    const auto start = std::chrono::steady_clock::now();
    rest_options.temporal_smoothing_frames = ChooseTemporalSmoothing(mesh, options.strain);
    rest_options.auto_smoothing_noise = 0;
    analysis.timings.strain_ms += MillisecondsSince(start);
  }
  analysis.temporal_smoothing_frames = rest_options.temporal_smoothing_frames;
  rest_options.reference = ReferencePose::kRest;
  StrainOptions previous_options = rest_options;
  previous_options.reference = ReferencePose::kPrevious;
  if (options.previous_lag_seconds > 0) {
    previous_options.previous_lag = options.previous_lag_seconds * options.frame_rate;
  }
  analysis.previous_lag_frames = previous_options.previous_lag;

  // The rest-pose field is dropped once the temporal stage has used it (unless the segments are
  // taken of it), so that only one M x N field pair is alive at a time.
  StrainField segmented;
  {
    auto start = std::chrono::steady_clock::now();
    StrainField rest = ComputeStrain(mesh, rest_options);
    const double rest_ms = MillisecondsSince(start);
    analysis.timings.strain_ms += rest_ms;
    analysis.degenerate_triangles = rest.degenerate_triangles;
    analysis.degenerate_voxels = rest.degenerate_voxels;
    analysis.rest_sigma = rest.sigma;
    analysis.rest_sigma_floor = rest.sigma_floor;
    analysis.rest_frame = rest.rest_frame;

    start = std::chrono::steady_clock::now();
    analysis.temporal = SegmentTemporally(rest, options.temporal);
    analysis.timings.temporal_ms = MillisecondsSince(start);
    report("strain (rest pose)", rest_ms);
    report("temporal", analysis.timings.temporal_ms);
    if (options.segment_reference == ReferencePose::kRest) segmented = std::move(rest);
  }

  auto start = std::chrono::steady_clock::now();
  if (options.segment_reference == ReferencePose::kPrevious) {
    segmented = ComputeStrain(mesh, previous_options);
    const double previous_ms = MillisecondsSince(start);
    analysis.timings.strain_ms += previous_ms;
    analysis.degenerate_triangles =
        std::max(analysis.degenerate_triangles, segmented.degenerate_triangles);
    analysis.previous_sigma = segmented.sigma;
    report("strain (previous pose)", previous_ms);
  }

  start = std::chrono::steady_clock::now();
  const TriangleAdjacency adjacency = BuildTriangleAdjacency(mesh.triangles());
  analysis.timings.adjacency_ms = MillisecondsSince(start);
  report("adjacency", analysis.timings.adjacency_ms);

  start = std::chrono::steady_clock::now();
  // With split_at_temporal_boundaries the temporal segments cut the voxel volume (frame 0 starts
  // the first segment and cuts nothing).
  const absl::Span<const int> cuts = options.spatiotemporal.split_at_temporal_boundaries
                                         ? absl::Span<const int>(analysis.temporal.boundaries)
                                         : absl::Span<const int>();
  SpatioTemporalOptions spatiotemporal = options.spatiotemporal;
  if (options.min_segment_seconds > 0) {
    spatiotemporal.min_segment_fraction = std::max(
        spatiotemporal.min_segment_fraction,
        std::min(1.0, options.min_segment_seconds * options.frame_rate / mesh.num_frames()));
  }
  analysis.spatiotemporal = SegmentSpatioTemporally(segmented, adjacency, spatiotemporal, cuts);
  analysis.timings.spatiotemporal_ms = MillisecondsSince(start);
  report("spatiotemporal", analysis.timings.spatiotemporal_ms);
  segmented = StrainField();

  start = std::chrono::steady_clock::now();
  analysis.graph = BuildEvolvingGraph(analysis.spatiotemporal, adjacency, options.graph);
  // Only the graph needed the per-voxel components; they take as much memory as a strain field.
  analysis.spatiotemporal.voxel_component = std::vector<int32_t>();
  analysis.timings.graph_ms = MillisecondsSince(start);
  report("graph", analysis.timings.graph_ms);

  if (options.compute_histograms) {
    start = std::chrono::steady_clock::now();
    // Validated above, and frame_rate > 0: cannot fail.
    analysis.histograms =
        ComputeStrainHistograms(mesh, options.frame_rate, options.histograms).value();
    analysis.timings.histograms_ms = MillisecondsSince(start);
    report("histograms", analysis.timings.histograms_ms);
  }
  return analysis;
}

}  // namespace gallop
