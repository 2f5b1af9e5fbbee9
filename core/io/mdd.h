// OBJ + MDD point caches <-> DeformingMesh: the OBJ gives the triangles and the vertex count, the
// MDD beside it (same stem) every frame's positions. MDD is big-endian: int32 frames, int32
// points, frames x float32 times, then frames x points x 3 float32. Format: docs/formats.md#mdd.
#ifndef GALLOP_CORE_IO_MDD_H_
#define GALLOP_CORE_IO_MDD_H_

#include <filesystem>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/obj.h"
#include "core/types.h"

namespace gallop {

// Reads NAME.obj and NAME.mdd; `obj_or_mdd` names either one (any other extension is
// INVALID_ARGUMENT), the other is found by replacing the extension. Positions of every frame come
// from the MDD; the OBJ's coordinates are not used, nor are the MDD's frame times (the frame rate
// is an analysis option). Errors: NOT_FOUND when either file is missing; INVALID_ARGUMENT (naming
// the file and the field) as ParseMdd(). The mesh's source is the MDD path.
absl::StatusOr<DeformingMesh> ReadObjMdd(const std::filesystem::path& obj_or_mdd);

// What ReadObjMdd() does once both files are read: `mdd` holds the MDD file's bytes, `mdd_name`
// names it (the mesh's source and every message's prefix); `obj` is the parsed OBJ named
// `obj_name`. INVALID_ARGUMENT for a file shorter than the 8-byte header, `frames` < 1, `points`
// != the OBJ's vertex count, a size other than 8 + 4 frames + 12 frames points bytes (checked
// before anything is allocated), a non-finite frame time, and whatever DeformingMesh::Create
// rejects (non-finite positions name the frame and vertex).
absl::StatusOr<DeformingMesh> ParseMdd(absl::string_view mdd, std::string mdd_name, MeshFrame obj,
                                       absl::string_view obj_name);

// Writes NAME.obj (frame 0 and the triangles) and NAME.mdd (all frames, frame p at time
// p / frame_rate seconds), replacing existing files; `obj_or_mdd` names either. INVALID_ARGUMENT
// for another extension or a frame_rate that is not positive and finite; I/O errors name the
// file.
absl::Status WriteObjMdd(const DeformingMesh& mesh, const std::filesystem::path& obj_or_mdd,
                         double frame_rate = 30);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_MDD_H_
