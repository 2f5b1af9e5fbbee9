// Core value types shared by every stage: the deforming mesh and its index types.
#ifndef GALLOP_CORE_TYPES_H_
#define GALLOP_CORE_TYPES_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace gallop {

// One row per triangle: three 0-based vertex indices, counter-clockwise as read from the source.
using TriangleMatrix = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
// One row per vertex: x, y, z in the source's units.
using PositionMatrix = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
// One row per frame, one column per triangle (M x N); the layout of every per-voxel field.
using VoxelMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// M frames of V vertex positions over one fixed list of N triangles (constant topology).
// Immutable once created; Create() is the only way to build one and validates everything the
// analysis relies on, so later stages take a DeformingMesh as proof of valid input.
class DeformingMesh {
 public:
  // `positions` holds frames * num_vertices * 3 floats, frame-major (frame p, vertex v, xyz at
  // positions[(p * num_vertices + v) * 3 + k]). `source` names the file or stream for messages.
  // `original_vertex_ids` is empty or holds, per vertex, its index in the user's own numbering
  // (Draco reorders vertices; results are shown on the user's numbering through it).
  // Errors (INVALID_ARGUMENT, message names source and the frame/vertex/triangle at fault):
  // fewer than 2 frames or 1 triangle, positions size not a multiple of num_vertices * 3,
  // vertex index out of range, a repeated vertex in a triangle, a non-finite coordinate.
  static absl::StatusOr<DeformingMesh> Create(TriangleMatrix triangles, int num_vertices,
                                              std::vector<float> positions, std::string source = "",
                                              std::vector<int32_t> original_vertex_ids = {});

  int num_frames() const { return num_frames_; }
  int num_vertices() const { return num_vertices_; }
  int num_triangles() const { return static_cast<int>(triangles_.rows()); }
  const TriangleMatrix& triangles() const { return triangles_; }
  const std::string& source() const { return source_; }
  const std::vector<int32_t>& original_vertex_ids() const { return original_vertex_ids_; }
  // All frames, frame-major, as described at Create().
  const std::vector<float>& positions() const { return positions_; }

  // Vertex positions of frame p (0 <= p < num_frames()), V x 3, a view into positions().
  Eigen::Map<const PositionMatrix> frame(int p) const {
    return Eigen::Map<const PositionMatrix>(
        positions_.data() + static_cast<size_t>(p) * num_vertices_ * 3, num_vertices_, 3);
  }

 private:
  DeformingMesh() = default;

  TriangleMatrix triangles_;
  int num_vertices_ = 0;
  int num_frames_ = 0;
  std::vector<float> positions_;
  std::string source_;
  std::vector<int32_t> original_vertex_ids_;
};

}  // namespace gallop

#endif  // GALLOP_CORE_TYPES_H_
