#include "core/io/frame_stack.h"

#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"

namespace gallop {
namespace {

// "file" or "file:line" of triangle t of `frame`.
std::string WhereIs(const std::filesystem::path& file, const MeshFrame& frame, Eigen::Index t) {
  if (frame.triangle_lines.empty()) return file.string();
  return absl::StrCat(file.string(), ":", frame.triangle_lines[t]);
}

// OK when `frame` (read from `file`) has the vertex count and the faces of `first`.
absl::Status CheckSameMesh(const MeshFrame& frame, const std::filesystem::path& file,
                           const MeshFrame& first, const std::string& first_name) {
  if (frame.num_vertices() != first.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat(file.string(), ": has ", frame.num_vertices(),
                                                   " vertices, expected ", first.num_vertices(),
                                                   " as in ", first_name));
  }
  if (frame.triangles.rows() != first.triangles.rows()) {
    return absl::InvalidArgumentError(absl::StrCat(file.string(), ": has ", frame.triangles.rows(),
                                                   " faces, expected ", first.triangles.rows(),
                                                   " as in ", first_name));
  }
  for (Eigen::Index t = 0; t < first.triangles.rows(); ++t) {
    if (frame.triangles.row(t) != first.triangles.row(t)) {
      return absl::InvalidArgumentError(
          absl::StrCat(WhereIs(file, frame, t), ": face ", t, " is (", frame.triangles(t, 0), ", ",
                       frame.triangles(t, 1), ", ", frame.triangles(t, 2), "), expected (",
                       first.triangles(t, 0), ", ", first.triangles(t, 1), ", ",
                       first.triangles(t, 2), ") as in ", first_name, " (0-based vertex indices)"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<DeformingMesh> ReadAndStackFrames(
    absl::Span<const std::filesystem::path> files,
    const std::function<absl::StatusOr<MeshFrame>(const std::filesystem::path&)>& read,
    std::string source) {
  const int num_files = static_cast<int>(files.size());
  std::vector<std::optional<absl::StatusOr<MeshFrame>>> frames(files.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < num_files; ++i) frames[i] = read(files[i]);

  for (int i = 0; i < num_files; ++i) {
    if (!frames[i]->ok()) return frames[i]->status();
  }
  if (num_files == 0) {
    return DeformingMesh::Create(TriangleMatrix(0, 3), 0, {}, std::move(source));
  }
  const MeshFrame& first = **frames[0];
  const std::string first_name = files[0].filename().string();
  std::vector<float> positions;
  positions.reserve(first.positions.size() * files.size());
  for (int i = 0; i < num_files; ++i) {
    const MeshFrame& frame = **frames[i];
    if (absl::Status same = CheckSameMesh(frame, files[i], first, first_name); !same.ok()) {
      return same;
    }
    positions.insert(positions.end(), frame.positions.begin(), frame.positions.end());
    if (i > 0) frames[i].reset();  // keep peak memory near one copy of the animation
  }
  TriangleMatrix triangles = first.triangles;
  const int num_vertices = first.num_vertices();
  return DeformingMesh::Create(std::move(triangles), num_vertices, std::move(positions),
                               std::move(source));
}

}  // namespace gallop
