// Per-voxel strain (SPEC.md section 1, thesis section 3.2): for triangle i at frame p, the
// deformation gradient F = U V^-1 of the triangle (plus its unit normal) against a reference
// pose, C = F^T F, and s = lambda_max + 1/lambda_min - 2 over the two in-plane eigenvalues of C,
// computed in closed form from the 2x2 in-plane problem. s >= 0 and s == 0 exactly for rigid
// motion; invariant to rigid motion and to one uniform scale of the whole animation.
// Normalisation: sigma = 2 mean(s), s_hat = 1 - exp(-s^2 / (2 sigma^2)) in [0, 1).
// Cost O(M N) with O(N) extra memory, frames processed in parallel (OpenMP); the optional position
// filters add a filtered copy of the positions (M V floats) and O((iterations + sigma) M V).
#ifndef GALLOP_CORE_STRAIN_H_
#define GALLOP_CORE_STRAIN_H_

#include <cstdint>

#include "core/types.h"

namespace gallop {

enum class ReferencePose {
  kRest,      // every frame against StrainOptions::rest_frame (temporal segmentation, SPEC 2)
  kPrevious,  // frame p against frame p-1, frame 0 reads 0 (spatio-temporal segmentation, SPEC 3)
};

enum class StrainNormalization {
  kGaussian,       // SPEC: s_hat = 1 - exp(-s^2 / (2 sigma^2)); high = deformed
  kThesisPrinted,  // the formula as printed in the thesis: exp(-s / (2 sigma^2)); rigid reads 1
  kNone,           // s_hat = s (raw strain), for inspection
};

struct StrainOptions {
  // Which pose each frame is compared against. Default: rest.
  ReferencePose reference = ReferencePose::kRest;
  // Rest frame index for ReferencePose::kRest, in [0, M). Default 0.
  int rest_frame = 0;
  // A triangle whose area, in either the reference or the current pose, is below this ratio
  // times the mean triangle area of frame 0 is degenerate at that voxel and gets strain 0.
  double degenerate_area_ratio = 1e-12;
  // How raw strains become normalized ones. Default: the SPEC's Gaussian form.
  StrainNormalization normalization = StrainNormalization::kGaussian;
  // Extension, off by default (0 = the SPEC). Vertex positions are low-pass filtered over the
  // surface before strains are taken: this many Taubin lambda|mu iterations (Taubin 1995,
  // lambda = 0.5, mu = -0.53, uniform weights over each vertex's edge neighbours) on every frame.
  // Independent vertex noise is white in space while articulated deformation is smooth, and
  // strain differentiates positions, so noise that would read as deformation everywhere is
  // removed while joints keep their strain; the filter is the same linear map on every frame, so
  // the result stays invariant to rigid motion and uniform scale, and it barely shrinks the
  // mesh. >= 0; costs O(iterations M V).
  int surface_smoothing_iterations = 0;
  // Extension, off by default (0 = the SPEC). Gaussian filter of every vertex's trajectory over
  // time with this standard deviation, in frames (truncated at 3 sigma, renormalised at the
  // ends), applied after the surface filter. >= 0; costs O(sigma M V).
  double temporal_smoothing_frames = 0;
};

struct StrainField {
  // M x N raw strains s >= 0 (row p = frame p, column i = triangle i).
  VoxelMatrix raw;
  // M x N normalized strains s_hat (see StrainNormalization).
  VoxelMatrix normalized;
  // The Gaussian width: 2 * mean(raw). 0 when every strain is 0 (then normalized is all 0).
  double sigma = 0;
  // Voxels at which the triangle was degenerate (strain forced to 0), and distinct triangles
  // degenerate at one voxel or more. A voxel with no reference (frame 0 under kPrevious) is
  // never counted.
  int64_t degenerate_voxels = 0;
  int degenerate_triangles = 0;
  // The absolute area below which a triangle is degenerate: degenerate_area_ratio times the
  // mean triangle area of frame 0, in squared source units.
  double degenerate_area = 0;
  StrainOptions options;
};

// Strain of every voxel of `mesh` against options.reference, normalized as options say.
// Requires options.rest_frame in [0, mesh.num_frames()) (asserted). Deterministic: the result
// does not depend on the number of threads. Thread-safe (reads only `mesh`).
StrainField ComputeStrain(const DeformingMesh& mesh, const StrainOptions& options = {});

// Recomputes `field->normalized` and `field->sigma` from `field->raw` with `normalization`
// (and records it in field->options). Lets a caller compare normalizations without recomputing
// strains; ComputeStrain calls it.
void NormalizeStrain(StrainNormalization normalization, StrainField* field);

}  // namespace gallop

#endif  // GALLOP_CORE_STRAIN_H_
