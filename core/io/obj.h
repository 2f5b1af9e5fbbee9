// Wavefront OBJ <-> DeformingMesh: one OBJ per frame in a folder, and the single-file parser that
// the folder reader and the OBJ+PC2 reader share.
#ifndef GALLOP_CORE_IO_OBJ_H_
#define GALLOP_CORE_IO_OBJ_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/io/frame_stack.h"
#include "core/types.h"

namespace gallop {

// Parses OBJ text. Reads `v x y z [...]` (extra components such as w or colour are ignored) and
// `f` statements whose corners are `v`, `v/vt`, `v//vn` or `v/vt/vn`, with 1-based or negative
// (relative to the vertices read so far) indices; a face with k > 3 corners becomes the fan
// (0, i, i + 1), i = 1 .. k - 2. Every other statement (vt, vn, g, o, s, usemtl, comments, ...)
// is skipped. Errors (INVALID_ARGUMENT, "<source>:<line>: ..."): a malformed number, a `v` with
// fewer than 3 coordinates, a face with fewer than 3 corners, index 0, an index outside the
// file's vertices, a face that repeats a vertex.
absl::StatusOr<MeshFrame> ParseObj(absl::string_view text, absl::string_view source);

// ParseObj() on the content of `file` (NOT_FOUND when it is missing).
absl::StatusOr<MeshFrame> ReadObjFile(const std::filesystem::path& file);

// OBJ text for `positions` (V x 3 floats, row-major) and `triangles`: one `v` per vertex printed
// with the shortest decimal that parses back to the same float (so a round trip is bit-exact),
// then one `f a b c` per triangle, 1-based.
std::string FormatObj(absl::Span<const float> positions, const TriangleMatrix& triangles);

// Reads a folder of per-frame OBJ files (extension .obj, any case), ordered by the last number in
// each file name (frame_2 before frame_10). Every frame must have the first file's vertex count and
// exactly its faces. Errors: NOT_FOUND for a missing folder; INVALID_ARGUMENT for a parse error,
// a file without a frame number, two files with the same number, a frame whose vertex count or
// face differs from the first file's (names the file, face and line), or whatever
// DeformingMesh::Create rejects (fewer than 2 frames, ...). The mesh's source is `dir`.
absl::StatusOr<DeformingMesh> ReadObjFolder(const std::filesystem::path& dir);

// Writes frame p of `mesh` to dir/frame_<p, zero-padded to 4 digits>.obj, each file carrying all
// triangles. Creates `dir` if needed. FAILED_PRECONDITION when `dir` already holds .obj files
// (they would be read back as extra frames); I/O errors name the file.
absl::Status WriteObjFolder(const DeformingMesh& mesh, const std::filesystem::path& dir);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_OBJ_H_
