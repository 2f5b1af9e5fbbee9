#include "core/types.h"

#include <cmath>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace gallop {

absl::StatusOr<DeformingMesh> DeformingMesh::Create(TriangleMatrix triangles, int num_vertices,
                                                    std::vector<float> positions,
                                                    std::string source,
                                                    std::vector<int32_t> original_vertex_ids) {
  const std::string where = source.empty() ? std::string("deforming mesh") : source;
  if (triangles.rows() < 1) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": has no triangles"));
  }
  if (num_vertices < 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": has ", num_vertices, " vertices, at least 3 are needed"));
  }
  const size_t frame_floats = static_cast<size_t>(num_vertices) * 3;
  if (positions.size() % frame_floats != 0) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": ", positions.size(),
                                                   " coordinates are not a whole number of ",
                                                   num_vertices, "-vertex frames"));
  }
  const size_t frames = positions.size() / frame_floats;
  if (frames < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": has ", frames, " frame(s), at least 2 are needed"));
  }
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int32_t v = triangles(t, k);
      if (v < 0 || v >= num_vertices) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": triangle ", t, " refers to vertex ", v, ", outside [0, ", num_vertices, ")"));
      }
    }
    if (triangles(t, 0) == triangles(t, 1) || triangles(t, 1) == triangles(t, 2) ||
        triangles(t, 0) == triangles(t, 2)) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": triangle ", t, " repeats a vertex (",
                                                     triangles(t, 0), ", ", triangles(t, 1), ", ",
                                                     triangles(t, 2), ")"));
    }
  }
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!std::isfinite(positions[i])) {
      const size_t frame = i / frame_floats;
      const size_t vertex = (i % frame_floats) / 3;
      return absl::InvalidArgumentError(absl::StrCat(where, ": frame ", frame, " vertex ", vertex,
                                                     " has a non-finite coordinate"));
    }
  }
  if (!original_vertex_ids.empty() &&
      original_vertex_ids.size() != static_cast<size_t>(num_vertices)) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": ", original_vertex_ids.size(),
                                                   " original vertex ids for ", num_vertices,
                                                   " vertices"));
  }
  DeformingMesh mesh;
  mesh.triangles_ = std::move(triangles);
  mesh.num_vertices_ = num_vertices;
  mesh.num_frames_ = static_cast<int>(frames);
  mesh.positions_ = std::move(positions);
  mesh.source_ = std::move(source);
  mesh.original_vertex_ids_ = std::move(original_vertex_ids);
  return mesh;
}

}  // namespace gallop
