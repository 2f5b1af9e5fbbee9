// The geometry of a glTF file that an animation moves: every triangle primitive of every mesh
// node of the scene, merged into one vertex and triangle list, with the node hierarchy, skins and
// morph targets that deform it. Checked against the file completely, so evaluating a clip over it
// (gltf_animation.h) indexes nothing unchecked.
#ifndef GALLOP_CORE_IO_GLTF_SCENE_H_
#define GALLOP_CORE_IO_GLTF_SCENE_H_

#include <Eigen/Core>
#include <map>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/types.h"

namespace tinygltf {
class Model;
}

namespace gallop {

// One triangle primitive as drawn by one node.
struct GltfPrimitive {
  int node = -1;
  // skins[] index when the node is skinned (then JOINTS_0/WEIGHTS_0 are present), else -1.
  int skin = -1;
  // Index of this primitive's vertex 0 in the merged mesh.
  int first_vertex = 0;
  int num_vertices = 0;
  // num_vertices * 3 bind-pose positions.
  std::vector<float> positions;
  // Three per triangle, indices into this primitive's vertices (checked).
  std::vector<uint32_t> indices;
  // Per JOINTS_n/WEIGHTS_n set: num_vertices * 4 joint slots (indices into the skin's joints,
  // checked) and their weights.
  std::vector<std::vector<uint32_t>> joints;
  std::vector<std::vector<float>> weights;
  // Per morph target: num_vertices * 3 POSITION displacements, or empty for a target that
  // displaces no position.
  std::vector<std::vector<float>> targets;
};

struct GltfSkin {
  // Node of each joint (checked to exist and to hang from a root).
  std::vector<int> joints;
  // One per joint; identity when the skin has no inverseBindMatrices.
  std::vector<Eigen::Matrix4d> inverse_bind;
};

struct GltfScene {
  std::vector<GltfPrimitive> primitives;
  TriangleMatrix triangles;  // merged, indices into the merged vertices
  int num_vertices = 0;
  // Per node: its parent (-1 for a root), whether it hangs from a root (a node in a cycle of
  // children does not), its morph target count (that of its mesh, 0 without) and the weights
  // used when no channel animates them (node.weights, else mesh.weights, else zeros).
  std::vector<int> parent;
  std::vector<bool> reached;
  std::vector<int> morph_targets;
  std::vector<std::vector<double>> default_weights;
  // Nodes that hang from a root, each after its parent.
  std::vector<int> order;
  std::map<int, GltfSkin> skins;
};

// Gathers the scene: model.defaultScene when set, else scene 0, else every root node; depth-first
// from its nodes in order, each mesh node's primitives in order. Primitives of mode other than
// TRIANGLES (4) are refused with the field named ("meshes[0].primitives[1].mode 1"), and so are
// a scene without triangles, a node listed twice or the child of two nodes, TRS values of the
// wrong length, attributes whose count differs from POSITION's, indices out of range or not a
// multiple of 3, joints beyond their skin, and every accessor fault of gltf_accessor.h.
// KHR_draco_mesh_compression primitives are decoded (without morph targets).
// RESOURCE_EXHAUSTED when the values read (positions, morph displacements, joints and weights of
// every primitive as instanced) exceed `max_values`: a mesh instanced by many nodes, or an
// accessor shared by many targets, is read again each time.
absl::StatusOr<GltfScene> GatherGltfScene(const tinygltf::Model& model, absl::string_view source,
                                          int64_t max_values);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_GLTF_SCENE_H_
