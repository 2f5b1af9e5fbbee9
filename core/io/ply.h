// PLY input and output: a folder of per-frame PLY files as an animation, and one pose with a
// colour per triangle for looking at segmentations in any mesh viewer (MeshLab, Blender,
// CloudCompare). Format: docs/formats.md#ply.
#ifndef GALLOP_CORE_IO_PLY_H_
#define GALLOP_CORE_IO_PLY_H_

#include <array>
#include <cstdint>
#include <filesystem>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/io/frame_stack.h"
#include "core/types.h"

namespace gallop {

// Parses one PLY file (format ascii, binary_little_endian or binary_big_endian 1.0): the x, y, z
// properties of element vertex (any scalar type) and the list property vertex_indices (or
// vertex_index) of element face, polygons fan-triangulated (0, i, i + 1) in file order; every
// other element and property is read past. Errors (INVALID_ARGUMENT, naming `source` and the
// header line, element item or face): a malformed header, an unknown type or format, a count
// the remaining bytes cannot hold (checked before anything is sized by it), truncated or
// malformed values, a face with fewer than 3 corners, a vertex index outside the vertices, a
// triangle repeating a vertex, no vertex or no face element.
absl::StatusOr<MeshFrame> ParsePly(absl::string_view bytes, absl::string_view source);

// ParsePly() on the content of `file` (NOT_FOUND when it is missing).
absl::StatusOr<MeshFrame> ReadPlyFile(const std::filesystem::path& file);

// Reads a folder of per-frame PLY files (extension .ply, any case) ordered by the last number in
// each file name, as ReadObjFolder() does for OBJ: every frame must have the first file's vertex
// count and exactly its faces. Errors as ReadObjFolder(), naming the file and face.
absl::StatusOr<DeformingMesh> ReadPlyFolder(const std::filesystem::path& dir);

// Writes `file` as binary little-endian PLY: element vertex (float x, y, z) and element face
// (list uchar int vertex_indices, uchar red, green, blue), face t coloured face_rgb[t].
// Replaces an existing file. Errors: INVALID_ARGUMENT (nothing written) when face_rgb.size() !=
// triangles.rows() or a triangle refers to a vertex outside [0, vertices.rows()), naming the
// triangle; the errno-derived code naming the file for I/O failures.
absl::Status WritePlyWithFaceColors(const std::filesystem::path& file,
                                    const PositionMatrix& vertices, const TriangleMatrix& triangles,
                                    absl::Span<const std::array<uint8_t, 3>> face_rgb);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_PLY_H_
