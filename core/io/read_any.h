// One entry point for every input form a user may hand over: a folder of per-frame .obj, .ply
// or .drc files, an OBJ + PC2 or OBJ + MDD pair, an explicit list of .drc files, a glTF or an FBX
// file.
#ifndef GALLOP_CORE_IO_READ_ANY_H_
#define GALLOP_CORE_IO_READ_ANY_H_

#include <filesystem>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/io/read_options.h"
#include "core/types.h"

namespace gallop {

// Reads the animation at `path`:
// - a folder holding .drc files (and no .obj or .ply) -> ReadDracoFolder();
// - a folder holding .obj files (and no .drc or .ply) -> ReadObjFolder();
// - a folder holding .ply files (and no .obj or .drc) -> ReadPlyFolder();
// - a file ending in .mdd, or an .obj with NAME.mdd and no NAME.pc2 beside it -> ReadObjMdd();
// - a file ending in .obj or .pc2 (any case) -> ReadObjPc2();
// - a file ending in .drc -> ReadDracoFrames({path}) (fails: one frame is not an animation);
// - a file ending in .gltf or .glb -> ReadGltf(path, options);
// - a file ending in .fbx -> ReadFbx(path, options) (the two readers `options` affect).
// Errors: NOT_FOUND when `path` does not exist; INVALID_ARGUMENT for any other file, a folder with
// none or more than one kind of frame file, and the chosen reader's own errors.
absl::StatusOr<DeformingMesh> ReadDeformingMesh(const std::filesystem::path& path,
                                                const DeformingMeshReadOptions& options = {});

// ReadDracoFrames(drc_files): the frames in the given order. NOT_FOUND for a missing file;
// INVALID_ARGUMENT for an empty list or a file whose extension is not .drc.
absl::StatusOr<DeformingMesh> ReadDeformingMesh(absl::Span<const std::filesystem::path> drc_files);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_READ_ANY_H_
