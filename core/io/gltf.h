// glTF 2.0 input (.gltf JSON with external or embedded buffers, .glb binary): the scene's
// triangle meshes moved by one animation clip (skinning, morph targets, node transforms),
// evaluated to one frame per sample time. docs/formats.md states the rules.
#ifndef GALLOP_CORE_IO_GLTF_H_
#define GALLOP_CORE_IO_GLTF_H_

#include <filesystem>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/read_options.h"
#include "core/types.h"

namespace tinygltf {
class Model;
}

namespace gallop {

// Reads `file` (.glb when it starts with the binary magic "glTF", else JSON; external buffer
// URIs resolve against its folder). The mesh is GatherGltfScene()'s merged scene, its frames
// EvaluateGltfAnimation() of the animation options.animation names (by name, else by index; empty
// for a file with exactly one) at options.sample_rate. The source of the result is the file.
// Errors (INVALID_ARGUMENT unless said, each naming the file and the field at fault): NOT_FOUND
// for a missing file, what tinygltf reports for bytes that are not glTF 2.0 (a truncated .glb,
// bad JSON, a buffer shorter than its byteLength), no animation, several and none chosen, no
// animation of the given name or index (the message lists the file's), and the errors of the
// accessor, scene and animation stages.
absl::StatusOr<DeformingMesh> ReadGltf(const std::filesystem::path& file,
                                       const DeformingMeshReadOptions& options = {});

// As ReadGltf() on bytes already in memory, named `source` in messages. Buffers must be embedded
// (the .glb BIN chunk or data: URIs): a URI naming a file is refused, nothing is read from disk.
absl::StatusOr<DeformingMesh> ParseGltf(absl::string_view bytes, std::string source,
                                        const DeformingMeshReadOptions& options = {});

// The stages of ReadGltf() after parsing, on a model already in memory (the FBX reader builds one
// from assimp's scene): the animation chosen as options.animation says, the merged scene, its
// frames. The result's source is `source`.
absl::StatusOr<DeformingMesh> DeformingMeshFromGltfModel(const tinygltf::Model& model,
                                                         std::string source,
                                                         const DeformingMeshReadOptions& options);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_GLTF_H_
