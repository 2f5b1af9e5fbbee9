// The per-frame file forms (a folder of OBJ or PLY files, one file per frame): the geometry one
// file yields, and the stacking of such frames into one DeformingMesh.
#ifndef GALLOP_CORE_IO_FRAME_STACK_H_
#define GALLOP_CORE_IO_FRAME_STACK_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/types.h"

namespace gallop {

// The geometry of one mesh file: its vertex positions and its faces as triangles.
struct MeshFrame {
  // num_vertices() * 3 floats, x y z of vertex i at [3 i, 3 i + 3), in file order.
  std::vector<float> positions;
  // 0-based vertex indices, one row per triangle, polygons fan-triangulated in file order.
  TriangleMatrix triangles;
  // 1-based line of the text statement each triangle came from (size triangles.rows()), or empty
  // for a binary source (messages then name the face alone).
  std::vector<int32_t> triangle_lines;

  int num_vertices() const { return static_cast<int>(positions.size() / 3); }
};

// Reads every file with `read` (in parallel; `read` must be thread-safe), then stacks the frames
// in the order of `files`: every frame must have the first file's vertex count and exactly its
// faces. Errors: the first failing read's status (in file order); INVALID_ARGUMENT naming the
// file (and line, when known), the face and both vertex triples for a frame that differs from
// the first, and whatever DeformingMesh::Create rejects (fewer than 2 frames, ...). The mesh's
// source is `source`. Peak memory stays near two copies of the animation.
absl::StatusOr<DeformingMesh> ReadAndStackFrames(
    absl::Span<const std::filesystem::path> files,
    const std::function<absl::StatusOr<MeshFrame>(const std::filesystem::path&)>& read,
    std::string source);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_FRAME_STACK_H_
