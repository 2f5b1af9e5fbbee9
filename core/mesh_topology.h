// Edge adjacency between triangles: two triangles are adjacent when they share an edge (two
// vertices). Built once per mesh in O(N + V) by bucketing edges by their smaller vertex; stored
// as CSR so that the per-voxel loops of the segmentation stages read it without indirection
// through containers.
#ifndef GALLOP_CORE_MESH_TOPOLOGY_H_
#define GALLOP_CORE_MESH_TOPOLOGY_H_

#include <cstdint>
#include <vector>

#include "absl/types/span.h"
#include "core/types.h"

namespace gallop {

struct TriangleAdjacency {
  // neighbours of triangle t are neighbors[offsets[t] .. offsets[t+1]), ascending, no duplicates.
  // offsets has num_triangles + 1 entries. Non-manifold edges (three or more triangles) join
  // every pair of triangles on them.
  std::vector<int32_t> offsets;
  std::vector<int32_t> neighbors;

  int num_triangles() const { return static_cast<int>(offsets.size()) - 1; }
  absl::Span<const int32_t> of(int t) const {
    return absl::MakeConstSpan(neighbors.data() + offsets[t], neighbors.data() + offsets[t + 1]);
  }
};

// Adjacency of `triangles` (0-based vertex indices >= 0, as DeformingMesh guarantees). Triangles
// sharing two or three vertex pairs are neighbours once. Deterministic; thread-safe.
TriangleAdjacency BuildTriangleAdjacency(const TriangleMatrix& triangles);

}  // namespace gallop

#endif  // GALLOP_CORE_MESH_TOPOLOGY_H_
