// The offline analysis of one deforming mesh (docs/method.md, strain to evolving graph): rest-pose
// strain -> temporal segmentation, previous-pose strain -> spatio-temporal segmentation -> evolving
// graph. The one place that chains the stages, shared by the `gallop` command line and the server.
// Cost is that of the stages: O(M N) for strain, segmentation and graphs, O(M^2 N) for the temporal
// Gram matrix.
#ifndef GALLOP_CORE_ANALYSIS_PIPELINE_H_
#define GALLOP_CORE_ANALYSIS_PIPELINE_H_

#include <functional>
#include <string_view>

#include "absl/status/status.h"
#include "core/analysis/evolving_graph.h"
#include "core/analysis/spatiotemporal_segmentation.h"
#include "core/analysis/strain.h"
#include "core/analysis/strain_histograms.h"
#include "core/analysis/temporal_segmentation.h"
#include "core/types.h"

namespace gallop {

struct AnalysisOptions {
  // Shared by both strain fields: rest_frame, degenerate_area_ratio and normalization apply to
  // both. `reference` is ignored: the temporal stage always uses the rest pose
  // (docs/method.md#temporal-segmentation), the spatio-temporal stage the pose `segment_reference`
  // names.
  StrainOptions strain;
  // The strain field the spatio-temporal stage segments. kPrevious is the thesis' choice.
  // Extension: kRest segments the rest-pose field the temporal stage used (one strain pass
  // fewer). Previous-pose strains see only what changed since the last frame, so vertex noise of
  // the size of one frame's motion swamps them, while a pose away from rest accumulates strain
  // far above the noise; the nodes then say which parts are bent away from rest, not which are
  // bending now.
  ReferencePose segment_reference = ReferencePose::kPrevious;
  // Extension, 0 = off: the previous-pose field's lag (StrainOptions::previous_lag) in seconds,
  // so that it spans the same motion at every frame rate; replaces strain.previous_lag.
  double previous_lag_seconds = 0;
  // Extension, 0 = off: segments smaller than this share of the triangles times seconds are
  // dropped too (a segment of k of the N triangles lasting t seconds has k t / N; the largest of
  // this, spatiotemporal.min_segment_fraction and min_segment_voxels applies). A share of the
  // M x N voxels lets a shorter clip of the same motion keep smaller segments; this does not
  // depend on the clip's length or frame rate. >= 0.
  double min_segment_seconds = 0;
  // The animation's playback rate, frames per second, > 0: a property of the input rather than
  // of the method, set by whoever knows it (the upload header, --frame-rate). Only lags given in
  // seconds read it.
  double frame_rate = 30;
  TemporalOptions temporal;
  SpatioTemporalOptions spatiotemporal;
  EvolvingGraphOptions graph;
  // Extension, off by default: per-frame strain histograms (core/analysis/strain_histograms.h)
  // under `histograms`, kept in Analysis::histograms for a method whose score weighs them in
  // (MethodOptions::histogram_weight). One more strain pass; independent of the stages above.
  bool compute_histograms = false;
  StrainHistogramOptions histograms;

  bool operator==(const AnalysisOptions&) const = default;
};

// Wall-clock time of each stage, in milliseconds.
struct AnalysisTimings {
  double strain_ms = 0;          // both strain fields (rest and previous pose)
  double temporal_ms = 0;        // Gram matrix, Ds and the recursive windows
  double adjacency_ms = 0;       // triangle edge adjacency
  double spatiotemporal_ms = 0;  // labelling, components, rectangle merging
  double graph_ms = 0;           // key frames and their graphs
  double histograms_ms = 0;      // compute_histograms only: their strain pass and binning

  double total_ms() const {
    return strain_ms + temporal_ms + adjacency_ms + spatiotemporal_ms + graph_ms + histograms_ms;
  }
};

// Everything the analysis found. The M x N strain matrices are not kept (they are the largest
// intermediate values); temporal.ds (M x M) is kept for the dissimilarity picture.
struct Analysis {
  int frames = 0;
  int triangles = 0;
  int vertices = 0;
  // Triangles degenerate at one frame or more (strain forced to 0), the larger of the rest- and
  // previous-pose counts (with M >= 2 both see every degenerate pose, so they normally agree).
  int degenerate_triangles = 0;
  // Voxels forced to 0 in the rest-pose field.
  int64_t degenerate_voxels = 0;
  // Gaussian widths (StrainField::sigma) of the rest- and previous-pose fields.
  double rest_sigma = 0;
  double previous_sigma = 0;
  // The rest-pose field's least width (StrainField::sigma_floor; 0 unless noise_sigma_factor).
  double rest_sigma_floor = 0;
  // The frame the rest-pose field was taken against (StrainField::rest_frame: rest_frame, the
  // frame RestPose::kClosestToMean chose, -1 for RestPose::kMeanMetric).
  int rest_frame = 0;
  // The previous-pose field's lag in frames (StrainOptions::previous_lag after
  // previous_lag_seconds); not used when the segments are taken of the rest-pose field.
  double previous_lag_frames = 1;
  // The temporal filter both fields used, in frames (StrainOptions::temporal_smoothing_frames
  // or the choice of auto_smoothing_noise).
  double temporal_smoothing_frames = 0;
  TemporalSegmentation temporal;
  SpatioTemporalSegmentation spatiotemporal;
  EvolvingGraph graph;
  // compute_histograms only (else 0 x 0): ComputeStrainHistograms(mesh, frame_rate, histograms),
  // one row of bins per frame from the first with a pose a whole lag back.
  Eigen::MatrixXd histograms;
  AnalysisTimings timings;
  AnalysisOptions options;
};

// Checks what the stages assert: rest_frame < num_frames, and every option of the analysis (and,
// with compute_histograms, of the histograms: ValidateStrainHistogramOptions too) within its range
// in the option table (core/option_table.h). OUT_OF_RANGE naming the option, its value and its
// range otherwise.
absl::Status ValidateAnalysisOptions(const AnalysisOptions& options, int num_frames);

// Called after each stage with its name ("strain (rest pose)", "temporal", "strain (previous
// pose)", "adjacency", "spatiotemporal", "graph", then "histograms" when computed, in that order)
// and its time in ms, on the calling thread; for progress display only.
using AnalysisStageCallback = std::function<void(std::string_view stage, double ms)>;

// Runs every stage on `mesh`. Requires ValidateAnalysisOptions(options, mesh.num_frames()) to be
// OK (asserted by the stages). Deterministic: the same mesh and options give the same result.
// Peak memory is about two M x N float matrices plus the M x M Ds matrix.
Analysis AnalyzeMesh(const DeformingMesh& mesh, const AnalysisOptions& options = {},
                     const AnalysisStageCallback& on_stage_done = nullptr);

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_PIPELINE_H_
