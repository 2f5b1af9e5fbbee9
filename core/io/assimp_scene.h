// An assimp scene (what assimp's importer makes of an FBX file) restated as the glTF 2.0 model
// that deforms the same way, so the glTF reader's scene gathering and clip evaluation
// (gltf_scene.h, gltf_animation.h) evaluate it: one glTF node per aiNode, one mesh of one
// triangle primitive per aiMesh, one skin per aiMesh with bones (joints: the bones' nodes,
// inverse bind matrices: their offset matrices), one animation per aiAnimation with a translation,
// rotation and scale channel per aiNodeAnim key list (LINEAR: linear for positions and scales,
// slerp for rotations). docs/formats.md states the rules.
#ifndef GALLOP_CORE_IO_ASSIMP_SCENE_H_
#define GALLOP_CORE_IO_ASSIMP_SCENE_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

struct aiScene;
namespace tinygltf {
class Model;
}

namespace gallop {

// Checks `scene` completely and converts it. Field names in errors are assimp's, as
// "meshes[0].bones[3].weights[5]" or "animations[0].channels[2].rotationKeys[4]"; each error is
// INVALID_ARGUMENT naming `source` unless said: no mesh drawn by a node, a face that is not a
// triangle, a vertex index out of range, a non-finite coordinate, matrix or key, a bone whose name
// is no node's or whose weight names a missing vertex or is not finite, more than 65535 bones in a
// mesh, a channel naming no node or without keys, keys whose times decrease, ticks per second
// not > 0 and finite, and morph (blend shape) channels, which are not supported.
// RESOURCE_EXHAUSTED when the vertex coordinates, bone weights and keys of the scene exceed
// `max_values`. Animations keep their names, so a clip is chosen by name or index as in glTF.
absl::StatusOr<tinygltf::Model> AssimpSceneToGltfModel(const aiScene& scene,
                                                       absl::string_view source,
                                                       int64_t max_values);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_ASSIMP_SCENE_H_
