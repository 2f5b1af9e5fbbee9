// Spatio-temporal segmentation (docs/method.md#spatio-temporal-segmentation, thesis section 5.3.1):
// voxels whose normalized previous-pose strain is >= tau_s are 'deformed'; connected components of
// deformed voxels (adjacent triangles in one frame, the same triangle in consecutive frames) are
// found with union-find in O(M N alpha); each component becomes a segment footprint x frame span,
// and segments whose rectangles share a voxel are merged until none overlap (rounds of a sweep over
// each triangle's segments sorted by first frame, O(F log F) for F footprint entries per round).
// Optional hole filling costs O(B h) per footprint for B boundary triangles and holes of <= h.
#ifndef GALLOP_CORE_ANALYSIS_SPATIOTEMPORAL_SEGMENTATION_H_
#define GALLOP_CORE_ANALYSIS_SPATIOTEMPORAL_SEGMENTATION_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/types/span.h"
#include "core/analysis/strain.h"
#include "core/mesh_topology.h"

namespace gallop {

struct SpatioTemporalOptions {
  // A voxel is deformed when its normalized previous-pose strain >= tau_s. Default 0.5.
  double tau_s = 0.5;
  // Components with fewer voxels than this are dropped before rectangles are formed (noise).
  // Default 0 (thesis: keep all).
  int64_t min_segment_voxels = 0;
  // Extension, off by default (0 = the thesis). Each footprint's holes -- connected components of
  // the remaining triangles -- holding at most this fraction of the mesh's triangles are added to
  // the footprint before rectangles are merged, making the segment the 'solid' region the thesis
  // draws (Figure 5-6(c)). Without it a triangle whose strain stays low inside a deforming
  // region becomes a rigid node of its own: on a skinned joint the neutral axis at the pivot
  // scales almost uniformly, which s = lmax + 1/lmin - 2 sees only at second order. A hole is any
  // such component touching the footprint, so a small tip beyond a deforming joint (or a strip
  // along an open boundary) is absorbed too: keep the fraction below the smallest part that
  // should stay a node of its own (0.01 suits the synthetic tubes). In [0, 1).
  double fill_holes_fraction = 0;
  // Extension, off by default (0 = the thesis). Components with fewer voxels than this fraction of
  // all M x N voxels are dropped as well (the larger of the two limits applies): a size relative
  // to the mesh and the clip, so that one setting suits meshes of 2k and 20k triangles. In [0, 1].
  double min_segment_fraction = 0;
  // Extension, off by default (1 = the thesis). Hysteresis on tau_s: voxels with s_hat >=
  // hysteresis_ratio * tau_s are candidates and connect as usual, but a component is kept only
  // when one of its voxels reaches tau_s itself. Joints whose strain dips below tau_s for a few
  // frames (or at a few triangles) stay one segment instead of breaking into flickering pieces,
  // without letting weak strain start segments of its own. In (0, 1].
  double hysteresis_ratio = 1;
  // Extension, off by default (false = the thesis). "Temporal segmentation before the spatial one"
  // (thesis section 1.2): no component continues across a temporal segment boundary, so every
  // spatio-temporal segment lies inside one temporal segment. SegmentSpatioTemporally only obeys
  // the cut frames it is given; AnalyzeMesh passes its temporal boundaries when this is set.
  bool split_at_temporal_boundaries = false;
  // Extension, off by default (0 = the thesis). Components whose footprint (the distinct
  // triangles they hold at any frame) is smaller than this fraction of the N triangles are
  // dropped as well: a limit that depends neither on the clip length nor on the frame rate,
  // unlike a voxel count. In [0, 1].
  double min_footprint_fraction = 0;

  bool operator==(const SpatioTemporalOptions&) const = default;
};

struct SpatioTemporalSegment {
  // T(C): every triangle the segment holds at some frame, ascending.
  std::vector<int32_t> triangles;
  // Frame span [first_frame, last_frame], inclusive.
  int first_frame = 0;
  int last_frame = 0;
  // Deformed voxels of the component(s) that formed it.
  int64_t deformed_voxels = 0;
};

struct SpatioTemporalSegmentation {
  // Segments after rectangle merging, ordered by (first_frame, smallest triangle).
  std::vector<SpatioTemporalSegment> segments;
  int num_frames = 0;
  int num_triangles = 0;
  // Deformed voxels in total, components found, and components/voxels dropped by
  // min_segment_voxels / min_segment_fraction. Under hysteresis, 'deformed' means a candidate
  // voxel of a component that reached tau_s; the others are rigid and appear in none of these.
  int64_t deformed_voxels = 0;
  int num_components = 0;
  int dropped_components = 0;
  int64_t dropped_voxels = 0;
  // Voxels of each component found (num_components entries, dropped ones included), in the
  // order of each component's first voxel (frame, then triangle).
  std::vector<int64_t> component_voxels;
  // Rounds of rectangle merging that changed something.
  int merge_rounds = 0;
  // Triangles added to footprints by fill_holes_fraction, counted once per footprint they joined.
  int64_t filled_triangles = 0;
  // The components that survived hysteresis and the size limits, before rectangles were formed
  // and merged ("kept components", numbered by first voxel): the frame span of each, and, M x N
  // frame-major (voxel (i, p) at p * N + i), the kept component of each deformed voxel or -1.
  // EvolvingGraphOptions::local_footprints builds its graphs from them (AnalyzeMesh then drops
  // voxel_component, as large as a strain field).
  std::vector<std::pair<int, int>> component_spans;
  std::vector<int32_t> voxel_component;
  SpatioTemporalOptions options;
};

// Segments the voxels of strain.normalized (M x N); `strain` should hold previous-pose strains
// (docs/method.md#spatio-temporal-segmentation). `adjacency` must be built from the same mesh (N
// triangles, asserted). Voxels of frames p - 1 and p are never connected for p in `cut_frames`
// (frames outside [1, M) are ignored; empty = the thesis). Requires M * N < 2^31. Deterministic;
// thread-safe.
SpatioTemporalSegmentation SegmentSpatioTemporally(const StrainField& strain,
                                                   const TriangleAdjacency& adjacency,
                                                   const SpatioTemporalOptions& options = {},
                                                   absl::Span<const int> cut_frames = {});

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_SPATIOTEMPORAL_SEGMENTATION_H_
