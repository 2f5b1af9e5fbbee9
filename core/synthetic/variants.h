// Transformations of a deforming mesh that keep its motion and change something a motion
// descriptor must not see: where and how large it is, how fast or how much of it is played, the
// mesh's resolution and noise, and the body's build. The retrieval benchmark makes its queries
// and its same-motion, other-body variants with them. Every function is deterministic (seeded
// where random) and returns a new mesh named "<source>+<tag>"; none changes the input. Errors:
// INVALID_ARGUMENT for an argument out of its range or a result that is no valid mesh (a
// coordinate that overflows float).
// Cost: O(M V) each (SubdivideUntil: O(M V) per level).
#ifndef GALLOP_CORE_SYNTHETIC_VARIANTS_H_
#define GALLOP_CORE_SYNTHETIC_VARIANTS_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/types.h"

namespace gallop::synthetic {

// x -> 3.7 R x + (12.5, -4, 7.25), R a rotation by 0.7-2.7 rad about an axis drawn from `seed`.
absl::StatusOr<DeformingMesh> RigidScale(const DeformingMesh& mesh, uint64_t seed);

// The same time span at `factor` (> 0) times the frame rate: round((M - 1) factor) + 1 frames
// (at least 2), each linearly interpolated between the two nearest source frames.
absl::StatusOr<DeformingMesh> Resample(const DeformingMesh& mesh, double factor);

// Every `step`-th frame (step >= 1) starting at frame 0: the frame rate divided by `step` with no
// interpolation, as an exporter that drops frames does. At least 2 frames are kept.
absl::StatusOr<DeformingMesh> Subsample(const DeformingMesh& mesh, int step);

// Frames [first, first + count), clamped to the clip and to at least 2 frames.
absl::StatusOr<DeformingMesh> Frames(const DeformingMesh& mesh, int first, int count);

// The middle `fraction` (in (0, 1]) of the frames: round(fraction M) frames from
// frame round((1 - fraction) M / 2) on.
absl::StatusOr<DeformingMesh> CropMiddle(const DeformingMesh& mesh, double fraction);

// The first `fraction` (in [0, 1)) of the frames dropped.
absl::StatusOr<DeformingMesh> LateStart(const DeformingMesh& mesh, double fraction);

// The diagonal of the axis-aligned box holding every vertex of every frame.
double BoundingBoxDiagonal(const DeformingMesh& mesh);

// Gaussian noise of standard deviation `fraction` x BoundingBoxDiagonal on every coordinate of
// every frame, drawn from `seed`.
absl::StatusOr<DeformingMesh> Noise(const DeformingMesh& mesh, double fraction, uint64_t seed);

// Midpoint subdivision (every triangle into four; each new vertex the mean of its edge's ends in
// every frame) repeated until the mesh has at least `min_triangles` triangles. The surface and its
// motion are unchanged; only the resolution grows.
absl::StatusOr<DeformingMesh> SubdivideUntil(const DeformingMesh& mesh, int min_triangles);

// Every vertex of every frame moved by `fraction` x BoundingBoxDiagonal along that frame's unit
// vertex normal (the area-weighted mean of its triangles' normals, so outward for a mesh whose
// triangles are counter-clockwise seen from outside): a thicker (> 0) or thinner (< 0) body
// doing the same motion. Vertices of no triangle and with a zero normal stay where they are.
absl::StatusOr<DeformingMesh> NormalOffset(const DeformingMesh& mesh, double fraction);

// Every frame's coordinate `axis` (0 = x, 1 = y, 2 = z) multiplied by `factor` (> 0) about the
// centre of the first frame's bounding box: a body stretched along one axis doing the same
// motion in the stretched space.
absl::StatusOr<DeformingMesh> AxisStretch(const DeformingMesh& mesh, int axis, double factor);

}  // namespace gallop::synthetic

#endif  // GALLOP_CORE_SYNTHETIC_VARIANTS_H_
