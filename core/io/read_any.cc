// Dispatch from a user's path to the reader for its form, by file extension and folder content.
#include "core/io/read_any.h"

#include <system_error>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/draco_frames.h"
#include "core/io/fbx.h"
#include "core/io/file_util.h"
#include "core/io/gltf.h"
#include "core/io/mdd.h"
#include "core/io/obj.h"
#include "core/io/pc2.h"
#include "core/io/ply.h"

namespace gallop {
namespace {

std::filesystem::path WithExtension(std::filesystem::path path, const char* extension) {
  return path.replace_extension(extension);
}

// A folder of per-frame files of one kind: .drc, .obj or .ply.
absl::StatusOr<DeformingMesh> ReadFrameFolder(const std::filesystem::path& path) {
  std::error_code ec;
  bool has_obj = false, has_drc = false, has_ply = false;
  for (std::filesystem::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    has_obj = has_obj || HasExtension(it->path(), ".obj");
    has_drc = has_drc || HasExtension(it->path(), ".drc");
    has_ply = has_ply || HasExtension(it->path(), ".ply");
  }
  if (ec) return absl::ErrnoToStatus(ec.value(), absl::StrCat(path.string(), ": cannot list"));
  if (int{has_obj} + int{has_drc} + int{has_ply} > 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(path.string(),
                     ": holds more than one kind of frame file (.obj, .ply, .drc); "
                     "keep one animation per folder"));
  }
  if (has_drc) return ReadDracoFolder(path);
  if (has_obj) return ReadObjFolder(path);
  if (has_ply) return ReadPlyFolder(path);
  return absl::InvalidArgumentError(
      absl::StrCat(path.string(), ": folder holds no .obj, .ply or .drc frames"));
}

}  // namespace

absl::StatusOr<DeformingMesh> ReadDeformingMesh(const std::filesystem::path& path,
                                                const DeformingMeshReadOptions& options) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    return absl::NotFoundError(absl::StrCat(path.string(), ": no such file or folder"));
  }
  if (std::filesystem::is_directory(status)) return ReadFrameFolder(path);
  if (HasExtension(path, ".mdd")) return ReadObjMdd(path);
  if (HasExtension(path, ".obj") && !std::filesystem::exists(WithExtension(path, ".pc2"), ec) &&
      std::filesystem::exists(WithExtension(path, ".mdd"), ec)) {
    return ReadObjMdd(path);
  }
  if (HasExtension(path, ".obj") || HasExtension(path, ".pc2")) return ReadObjPc2(path);
  if (HasExtension(path, ".drc")) {
    return ReadDracoFrames(absl::MakeConstSpan(&path, 1));
  }
  if (HasExtension(path, ".gltf") || HasExtension(path, ".glb")) {
    return ReadGltf(path, options);
  }
  if (HasExtension(path, ".fbx")) return ReadFbx(path, options);
  return absl::InvalidArgumentError(
      absl::StrCat(path.string(),
                   ": not a deforming mesh (expected a folder of .obj, .ply or .drc frames, "
                   "an .obj with its .pc2 or .mdd point cache, a .gltf/.glb or an .fbx file)"));
}

absl::StatusOr<DeformingMesh> ReadDeformingMesh(absl::Span<const std::filesystem::path> drc_files) {
  if (drc_files.empty()) return absl::InvalidArgumentError("no .drc files given");
  for (const auto& file : drc_files) {
    if (!HasExtension(file, ".drc")) {
      return absl::InvalidArgumentError(absl::StrCat(file.string(), ": not a .drc file"));
    }
  }
  return ReadDracoFrames(drc_files);
}

}  // namespace gallop
