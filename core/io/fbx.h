// Autodesk FBX input (binary or ASCII), read with assimp: the scene's triangle meshes moved by
// one animation stack (skinning and node transforms), evaluated to one frame per sample time by
// the glTF reader's evaluation (assimp_scene.h). docs/formats.md states the rules and the FBX
// features that are not supported.
#ifndef GALLOP_CORE_IO_FBX_H_
#define GALLOP_CORE_IO_FBX_H_

#include <filesystem>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/read_options.h"
#include "core/types.h"

namespace gallop {

// Reads `file` as ParseFbx() does its bytes; nothing else is read from disk (textures and other
// files the FBX names are not looked for). NOT_FOUND for a missing file.
absl::StatusOr<DeformingMesh> ReadFbx(const std::filesystem::path& file,
                                      const DeformingMeshReadOptions& options = {});

// Imports `bytes` (binary FBX, starting "Kaydara FBX Binary", or ASCII FBX with an
// FBXHeaderExtension in its first 4 KiB) with assimp, vertices numbered in order of first use by
// the mesh's polygons, then evaluates it as AssimpSceneToGltfModel() and the glTF reader's stages
// (DeformingMeshFromGltfModel()) do: animation chosen by options.animation, sampled at
// options.sample_rate. The source of the result is `source`. Errors (INVALID_ARGUMENT naming
// `source` unless said): bytes that are not FBX, what assimp reports for a file it cannot import
// (a truncated file, a bad token), every error of AssimpSceneToGltfModel() and of the glTF stages
// (no animation, several and none chosen, no animation of that name or index);
// RESOURCE_EXHAUSTED past options.max_coordinates.
absl::StatusOr<DeformingMesh> ParseFbx(absl::string_view bytes, std::string source,
                                       const DeformingMeshReadOptions& options = {});

}  // namespace gallop

#endif  // GALLOP_CORE_IO_FBX_H_
