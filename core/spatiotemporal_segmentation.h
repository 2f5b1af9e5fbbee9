// Spatio-temporal segmentation (SPEC.md section 3, thesis section 5.3.1): voxels whose normalized
// previous-pose strain is >= tau_s are 'deformed'; connected components of deformed voxels
// (adjacent triangles in one frame, the same triangle in consecutive frames) are found with
// union-find in O(M N alpha); each component becomes a segment footprint x frame span, and
// segments whose rectangles share a voxel are merged until none overlap.
#ifndef GALLOP_CORE_SPATIOTEMPORAL_SEGMENTATION_H_
#define GALLOP_CORE_SPATIOTEMPORAL_SEGMENTATION_H_

#include <cstdint>
#include <vector>

#include "core/mesh_topology.h"
#include "core/strain.h"

namespace gallop {

struct SpatioTemporalOptions {
  // A voxel is deformed when its normalized previous-pose strain >= tau_s. Default 0.5.
  double tau_s = 0.5;
  // Components with fewer voxels than this are dropped before rectangles are formed (noise).
  // Default 0 (thesis: keep all).
  int64_t min_segment_voxels = 0;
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
  // min_segment_voxels.
  int64_t deformed_voxels = 0;
  int num_components = 0;
  int dropped_components = 0;
  int64_t dropped_voxels = 0;
  SpatioTemporalOptions options;
};

// `strain` must hold previous-pose strains; `adjacency` must be built from the same mesh.
SpatioTemporalSegmentation SegmentSpatioTemporally(const StrainField& strain,
                                                   const TriangleAdjacency& adjacency,
                                                   const SpatioTemporalOptions& options = {});

}  // namespace gallop

#endif  // GALLOP_CORE_SPATIOTEMPORAL_SEGMENTATION_H_
