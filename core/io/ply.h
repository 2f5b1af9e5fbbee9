// PLY output of one pose with a colour per triangle, for looking at segmentations in any mesh
// viewer (MeshLab, Blender, CloudCompare).
#ifndef GALLOP_CORE_IO_PLY_H_
#define GALLOP_CORE_IO_PLY_H_

#include <array>
#include <cstdint>
#include <filesystem>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "core/types.h"

namespace gallop {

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
