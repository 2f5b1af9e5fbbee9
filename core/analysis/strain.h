// Per-voxel strain (docs/method.md#strain, thesis section 3.2): for triangle i at frame p, the
// deformation gradient F = U V^-1 of the triangle (plus its unit normal) against a reference
// pose, C = F^T F, and s = lambda_max + 1/lambda_min - 2 over the two in-plane eigenvalues of C,
// computed in closed form from the 2x2 in-plane problem. s >= 0 and s == 0 exactly for rigid
// motion; invariant to rigid motion and to one uniform scale of the whole animation.
// Normalisation: sigma = 2 mean(s), s_hat = 1 - exp(-s^2 / (2 sigma^2)) in [0, 1).
// Cost O(M N) with O(N) extra memory, frames processed in parallel (OpenMP); the optional filters
// add a smoothed copy of the positions (M V floats) with O(iterations M V), and O(sigma M N).
#ifndef GALLOP_CORE_ANALYSIS_STRAIN_H_
#define GALLOP_CORE_ANALYSIS_STRAIN_H_

#include <cstdint>

#include "core/types.h"

namespace gallop {

enum class ReferencePose {
  kRest,      // every frame against StrainOptions::rest_frame (temporal segmentation)
  kPrevious,  // frame p against frame p-lag (lag 1: the thesis), frame 0 reads 0
};

// Which pose ReferencePose::kRest compares against.
enum class RestPose {
  kFrame,  // frame StrainOptions::rest_frame (the thesis)
  // Extension: each triangle's metric (edge Gram matrix) averaged over the clip's frames. Frame
  // 0 of a clip is wherever the clip happens to start; a crop or a later start of the same
  // motion gets another frame 0 but nearly the same average pose, so its strains stay close
  // to those of the whole. Still invariant to rigid motion and uniform scale.
  kMeanMetric,
  // Extension: the frame whose strains against the mean metric are smallest in total (the
  // first such), i.e. a real pose of the clip nearest its average one; costs a second pass.
  kClosestToMean,
};

enum class StrainNormalization {
  kGaussian,       // the default: s_hat = 1 - exp(-s^2 / (2 sigma^2)); high = deformed
  kThesisPrinted,  // the formula as printed in the thesis: exp(-s / (2 sigma^2)); rigid reads 1
  kNone,           // s_hat = s (raw strain), for inspection
};

struct StrainOptions {
  // Which pose each frame is compared against. Default: rest.
  ReferencePose reference = ReferencePose::kRest;
  // Rest frame index for ReferencePose::kRest, in [0, M). Default 0.
  int rest_frame = 0;
  // What ReferencePose::kRest compares against; kFrame reads rest_frame, the others ignore it.
  RestPose rest_pose = RestPose::kFrame;
  // Extension for ReferencePose::kPrevious, 1 = the thesis: frame p is compared against the pose
  // at time p - previous_lag frames, frame 0 when that is before the clip (frame 0 reads 0). A
  // fractional time takes the triangles' metrics (edge Gram matrices) linearly interpolated
  // between its two frames, which keeps rigid motion at zero strain; so a lag given in seconds
  // means the same at any frame rate. One frame's motion is small against vertex noise, several
  // frames' motion is not, and unlike a fixed rest pose the reference moves with the clip: a
  // clip cut from a longer one gets the longer one's strains after its first previous_lag
  // frames. > 0 and finite.
  double previous_lag = 1;
  // A triangle whose area, in either the reference or the current pose, is below this ratio
  // times the mean triangle area of frame 0 is degenerate at that voxel and gets strain 0.
  double degenerate_area_ratio = 1e-12;
  // How raw strains become normalized ones. Default: the Gaussian form
  // (docs/method.md#normalisation).
  StrainNormalization normalization = StrainNormalization::kGaussian;
  // Extension, off by default (0 = the thesis). Vertex positions are low-pass filtered over the
  // surface before strains are taken: this many Taubin lambda|mu iterations (Taubin 1995,
  // lambda = 0.5, mu = -0.53, uniform weights over each vertex's edge neighbours) on every frame.
  // Independent vertex noise is white in space while articulated deformation is smooth, and
  // strain differentiates positions, so noise that would read as deformation everywhere is
  // removed while joints keep their strain; the filter is the same linear map on every frame, so
  // the result stays invariant to rigid motion and uniform scale, and it barely shrinks the
  // mesh. >= 0; costs O(iterations M V).
  int surface_smoothing_iterations = 0;
  // Extension, off by default (0). When > 0, a mesh finer than this resolution gets more
  // Taubin iterations, so that the filter reaches as far over the surface, relative to the
  // body's size, as surface_smoothing_iterations reach on a mesh whose mean edge is this
  // fraction of its bounding-box diagonal: round(iterations (this / e)^2) for a mesh of relative
  // mean edge e = RelativeMeanEdge(mesh) below it (the iterated filter's reach grows as the
  // square root of the iterations, counted in edges), at most kMaxSurfaceSmoothingIterations.
  // Vertex noise of one size relative to the body then leaves the same strain on every
  // resolution instead of more on finer meshes, whose smaller triangles turn the same noise
  // into larger strains. Coarser meshes keep surface_smoothing_iterations. Finite, >= 0.
  double surface_smoothing_edge = 0;
  // Extension, off by default (0 = the thesis). Each triangle's metric (its edge Gram matrix, the
  // first fundamental form) is averaged over time with a Gaussian of this standard deviation,
  // in frames (truncated at 3 sigma, renormalised at the ends and over the frames where the
  // triangle is not degenerate), before strains are taken from it. Noise between consecutive
  // frames looks like deformation to previous-pose strains; averaging metrics instead of
  // positions leaves a rigidly moving triangle's metric, hence its zero strain, untouched
  // (averaged positions of a rotating limb would shrink it). >= 0; costs O(sigma M N).
  double temporal_smoothing_frames = 0;
  // Extension, off by default (0 = the thesis). Normalised strains are taken of the raw strain
  // lowered by this factor times the estimated mean noise strain and clamped at 0; sigma stays
  // 2 mean(raw). The noise strain is the mean one-frame strain under the temporal filter used
  // minus the signal part S / (S + N) of the unfiltered one (estimated as for
  // auto_smoothing_noise). A clean animation has no noise part and
  // keeps its strains; a still one under vertex noise, all noise, reads rigid instead of
  // having its noise normalised into 'deformation'. >= 0; costs two more strain passes.
  double noise_floor = 0;
  // Extension, off by default (0 = the thesis). The normalisation width sigma is at least this
  // factor times 2 x the estimated mean noise strain (the unfiltered noise part of the one-frame
  // strains, estimated as for auto_smoothing_noise on the surface-filtered positions). Under
  // pure noise the rest-pose sigma is about 2 x that noise strain, so the thesis' relative
  // normalisation turns a still animal's noise into 'deformation' at tau_s; with the floor,
  // strains of the noise's size stay below it. A clean animation's estimate is 0: its strains
  // are unchanged. >= 0; costs two more strain passes over a sample of the triangles (every
  // k-th, at least 4096 of them).
  double noise_sigma_factor = 0;
  // Extension, off by default (0 = the thesis' sigma = 2 mean(s) of the clip). When > 0, sigma
  // is this value (still at least the noise floor above). Strain is dimensionless, so one
  // absolute width is invariant to rigid motion and scale too; unlike the clip's own mean it
  // does not change when the clip is cut, so a crop keeps its source's normalised strains.
  // Finite, >= 0.
  double fixed_sigma = 0;
  // Extension, off by default (0 = the thesis). When > 0, ComputeStrain ignores
  // temporal_smoothing_frames and uses ChooseTemporalSmoothing(mesh, options) instead: the
  // smallest filter at which the estimated noise-to-signal ratio of the strains is at most this.
  // Smooth deformation accumulates over frames (a triangle's strain against two frames back is
  // about twice that against one frame back) while independent noise does not (1x; a filter
  // correlates it, which the estimate accounts for), so clean animations keep sigma 0 and noisy
  // ones get just enough filtering. >= 0.
  double auto_smoothing_noise = 0;

  bool operator==(const StrainOptions&) const = default;
};

// The most surface-filter iterations StrainOptions::surface_smoothing_edge asks for.
inline constexpr int kMaxSurfaceSmoothingIterations = 20000;

// The mean length of frame 0's triangle edges (each triangle's three) over the diagonal of
// frame 0's bounding box; 0 for a degenerate frame 0 (all vertices at one point).
double RelativeMeanEdge(const DeformingMesh& mesh);

// The Taubin iterations ComputeStrain runs on `mesh` under `options` (see
// StrainOptions::surface_smoothing_edge).
int SurfaceSmoothingIterations(const DeformingMesh& mesh, const StrainOptions& options);

// The temporal_smoothing_frames that auto_smoothing_noise selects for `mesh`. 0 unless the
// mean one-frame strain of the unfiltered mesh is more than twice that of the mesh after
// max(surface_smoothing_iterations, 20) Taubin iterations (noise is white over the surface,
// deformation smooth; a coarsely sampled fast motion must not pass for noise). Otherwise the
// first sigma of 0, 0.5, 1, 1.5, 2, 3, 4 frames at which the noise-to-signal estimate N / S is
// at most options.auto_smoothing_noise, the last one if none is. With R = (mean strain of frame p
// against p - 2) / (mean strain against p - 1) over p >= 2, surface and temporal filters
// applied, and r the R of filtered white noise (1 unfiltered), R = (2 S + r N) / (S + N), so
// N / S = (2 - R) / (R - r) (infinite when R <= r). 0 when the mesh has fewer than 3 frames or
// no strain. Costs two strain passes per sigma tried.
double ChooseTemporalSmoothing(const DeformingMesh& mesh, const StrainOptions& options);

struct StrainField {
  // M x N raw strains s >= 0 (row p = frame p, column i = triangle i).
  VoxelMatrix raw;
  // M x N normalized strains s_hat (see StrainNormalization).
  VoxelMatrix normalized;
  // The Gaussian width: max(2 * mean(raw) or StrainOptions::fixed_sigma, sigma_floor). 0 when
  // every strain is 0 (then normalized is all 0).
  double sigma = 0;
  // Voxels at which the triangle was degenerate (strain forced to 0), and distinct triangles
  // degenerate at one voxel or more. A voxel with no reference (frame 0 under kPrevious) is
  // never counted.
  int64_t degenerate_voxels = 0;
  int degenerate_triangles = 0;
  // The absolute area below which a triangle is degenerate: degenerate_area_ratio times the
  // mean triangle area of frame 0, in squared source units.
  double degenerate_area = 0;
  // The amount subtracted from every raw strain before normalising, by StrainOptions::noise_floor
  // (0 when off); `raw` itself is not lowered.
  double noise_floor = 0;
  // The least sigma the normalisation uses, by StrainOptions::noise_sigma_factor (0 when off).
  double sigma_floor = 0;
  // The temporal filter used, in frames (StrainOptions::temporal_smoothing_frames, or the
  // choice of auto_smoothing_noise).
  double temporal_smoothing_frames = 0;
  // Under ReferencePose::kRest, the frame the strains are taken against: rest_frame, the frame
  // RestPose::kClosestToMean chose, or -1 for RestPose::kMeanMetric. -1 under kPrevious.
  int rest_frame = -1;
  StrainOptions options;
};

// Strain of every voxel of `mesh` against options.reference, normalized as options say.
// Requires options.rest_frame in [0, mesh.num_frames()) (asserted). Deterministic: the result
// does not depend on the number of threads. Thread-safe (reads only `mesh`).
StrainField ComputeStrain(const DeformingMesh& mesh, const StrainOptions& options = {});

// Recomputes `field->normalized` and `field->sigma` from `field->raw`, `field->noise_floor` and
// `field->sigma_floor` with `normalization` (and records it in field->options). Lets a caller
// compare normalizations without recomputing strains; ComputeStrain calls it.
void NormalizeStrain(StrainNormalization normalization, StrainField* field);

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_STRAIN_H_
