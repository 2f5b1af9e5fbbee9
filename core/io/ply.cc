// Binary little-endian PLY with per-face colour: the header, then V * 12 vertex bytes and
// N * 16 face bytes, assembled in one buffer and written at once; O(V + N).
#include "core/io/ply.h"

#include <bit>
#include <cstring>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/io/file_util.h"

namespace gallop {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY body is copied from memory as little-endian");

template <typename T>
void Append(std::string* out, const T& value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace

absl::Status WritePlyWithFaceColors(const std::filesystem::path& file,
                                    const PositionMatrix& vertices, const TriangleMatrix& triangles,
                                    absl::Span<const std::array<uint8_t, 3>> face_rgb) {
  if (face_rgb.size() != static_cast<size_t>(triangles.rows())) {
    return absl::InvalidArgumentError(absl::StrCat(file.string(), ": ", face_rgb.size(),
                                                   " face colours for ", triangles.rows(),
                                                   " triangles"));
  }
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (triangles(t, k) < 0 || triangles(t, k) >= vertices.rows()) {
        return absl::InvalidArgumentError(absl::StrCat(file.string(), ": triangle ", t,
                                                       " refers to vertex ", triangles(t, k),
                                                       ", outside [0, ", vertices.rows(), ")"));
      }
    }
  }
  std::string out = absl::StrCat(
      "ply\nformat binary_little_endian 1.0\ncomment written by gallop\nelement vertex ",
      vertices.rows(), "\nproperty float x\nproperty float y\nproperty float z\nelement face ",
      triangles.rows(),
      "\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nend_header\n");
  out.reserve(out.size() + static_cast<size_t>(vertices.rows()) * 12 +
              static_cast<size_t>(triangles.rows()) * 16);
  // PositionMatrix is row-major: the vertex block is its storage as is.
  out.append(reinterpret_cast<const char*>(vertices.data()),
             static_cast<size_t>(vertices.size()) * sizeof(float));
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    Append(&out, uint8_t{3});
    for (int k = 0; k < 3; ++k) Append(&out, triangles(t, k));
    out.append(reinterpret_cast<const char*>(face_rgb[t].data()), 3);
  }
  return WriteStringToFile(file, out);
}

}  // namespace gallop
