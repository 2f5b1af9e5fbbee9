// Dispatch from a user's path to the reader for its form, by file extension and folder content.
#include "core/io/read_any.h"

#include <system_error>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/draco_frames.h"
#include "core/io/file_util.h"
#include "core/io/gltf.h"
#include "core/io/obj.h"
#include "core/io/pc2.h"

namespace gallop {

absl::StatusOr<DeformingMesh> ReadDeformingMesh(const std::filesystem::path& path,
                                                const DeformingMeshReadOptions& options) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    return absl::NotFoundError(absl::StrCat(path.string(), ": no such file or folder"));
  }
  if (std::filesystem::is_directory(status)) {
    bool has_obj = false;
    bool has_drc = false;
    for (std::filesystem::directory_iterator it(path, ec), end; !ec && it != end;
         it.increment(ec)) {
      if (!it->is_regular_file(ec)) continue;
      has_obj = has_obj || HasExtension(it->path(), ".obj");
      has_drc = has_drc || HasExtension(it->path(), ".drc");
    }
    if (ec) return absl::ErrnoToStatus(ec.value(), absl::StrCat(path.string(), ": cannot list"));
    if (has_obj && has_drc) {
      return absl::InvalidArgumentError(absl::StrCat(
          path.string(), ": holds both .obj and .drc files; keep one animation per folder"));
    }
    if (has_drc) return ReadDracoFolder(path);
    if (has_obj) return ReadObjFolder(path);
    return absl::InvalidArgumentError(
        absl::StrCat(path.string(), ": folder holds neither .obj nor .drc frames"));
  }
  if (HasExtension(path, ".obj") || HasExtension(path, ".pc2")) {
    return ReadObjPc2(path);
  }
  if (HasExtension(path, ".drc")) {
    return ReadDracoFrames(absl::MakeConstSpan(&path, 1));
  }
  if (HasExtension(path, ".gltf") || HasExtension(path, ".glb")) {
    return ReadGltf(path, options);
  }
  return absl::InvalidArgumentError(
      absl::StrCat(path.string(),
                   ": not a deforming mesh (expected a folder of .obj or .drc "
                   "frames, an .obj/.pc2 pair, or a .gltf/.glb file)"));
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
