// OBJ + PC2 (POINTCACHE2) pairs <-> DeformingMesh: the OBJ gives the triangles and the vertex
// count, the PC2 beside it (same stem) every frame's positions. Format: docs/formats.md#pc2.
#ifndef GALLOP_CORE_IO_PC2_H_
#define GALLOP_CORE_IO_PC2_H_

#include <filesystem>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/obj.h"
#include "core/types.h"

namespace gallop {

// Reads NAME.obj and NAME.pc2; `obj_or_pc2` names either one (any other extension is
// INVALID_ARGUMENT), the other is found by replacing the extension. Positions of every frame,
// frame 0 included, come from the PC2; the OBJ's own coordinates are not used.
// Errors: NOT_FOUND when either file is missing; INVALID_ARGUMENT (message names the file and the
// header field) for a bad magic, version != 1, `points` != the OBJ's vertex count, `samples` < 1,
// a file size other than 32 + samples * points * 12 bytes (truncated or trailing data), OBJ parse
// errors, and whatever DeformingMesh::Create rejects. The mesh's source is the PC2 path.
absl::StatusOr<DeformingMesh> ReadObjPc2(const std::filesystem::path& obj_or_pc2);

// What ReadObjPc2() does once both files are read: `pc2` holds the PC2 file's bytes and
// `pc2_name` names it (the mesh's source and the prefix of every message); `obj` is the parsed
// OBJ, named `obj_name` in the `points` message. Errors: INVALID_ARGUMENT as ReadObjPc2().
absl::StatusOr<DeformingMesh> ParsePc2(absl::string_view pc2, std::string pc2_name, MeshFrame obj,
                                       absl::string_view obj_name);

// Writes NAME.obj (frame 0 and the triangles, shortest round-trip decimals) and NAME.pc2 (all
// frames, start_frame 0, sample_rate 1), replacing existing files; `obj_or_pc2` names either.
// INVALID_ARGUMENT for another extension; I/O errors name the file.
absl::Status WriteObjPc2(const DeformingMesh& mesh, const std::filesystem::path& obj_or_pc2);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_PC2_H_
