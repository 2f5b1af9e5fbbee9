#include "core/io/assimp_scene.h"

#include <assimp/scene.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/gltf_buffer.h"
#include "core/io/tinygltf.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

// glTF JOINTS_n holds unsigned shorts here.
constexpr unsigned kMaxBones = 65535;

absl::Status Invalid(absl::string_view source, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(source, ": ", what));
}

bool Finite(const aiVector3D& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool Finite(const aiQuaternion& q) {
  return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
}
bool Finite(const aiMatrix4x4& m) {
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) {
      if (!std::isfinite(m[r][c])) return false;
    }
  }
  return true;
}

// The node tree flattened depth-first: nodes[i] is glTF node i, its first-listed name wins.
struct NodeTable {
  std::vector<const aiNode*> nodes;
  std::map<std::string, int> by_name;
};

NodeTable FlattenNodes(const aiNode* root) {
  NodeTable table;
  // A node reached twice (listed as a child twice, or in a cycle) is listed once; the glTF
  // stage then refuses the duplicate child.
  std::set<const aiNode*> seen;
  std::vector<const aiNode*> stack = {root};
  while (!stack.empty()) {
    const aiNode* node = stack.back();
    stack.pop_back();
    if (!seen.insert(node).second) continue;
    table.by_name.emplace(node->mName.C_Str(), static_cast<int>(table.nodes.size()));
    table.nodes.push_back(node);
    for (unsigned c = node->mNumChildren; c-- > 0;) {
      if (node->mChildren[c] != nullptr) stack.push_back(node->mChildren[c]);
    }
  }
  return table;
}

absl::Status CheckMesh(const aiMesh& mesh, const std::string& field, absl::string_view source) {
  if (mesh.mNumVertices > 0 && mesh.mVertices == nullptr) {
    return Invalid(source,
                   absl::StrCat(field, " has ", mesh.mNumVertices, " vertices but no positions"));
  }
  for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
    if (!Finite(mesh.mVertices[v])) {
      return Invalid(source, absl::StrCat(field, ".vertices[", v, "] is not finite"));
    }
  }
  if (mesh.mNumFaces == 0 || mesh.mFaces == nullptr) {
    return Invalid(source, absl::StrCat(field, " has no faces"));
  }
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    const aiFace& face = mesh.mFaces[f];
    if (face.mNumIndices != 3 || face.mIndices == nullptr) {
      return Invalid(source,
                     absl::StrCat(field, ".faces[", f, "] has ", face.mNumIndices,
                                  " corners; only triangles are read (triangulate before export)"));
    }
    for (unsigned k = 0; k < 3; ++k) {
      if (face.mIndices[k] >= mesh.mNumVertices) {
        return Invalid(source, absl::StrCat(field, ".faces[", f, "].indices[", k, "]: vertex ",
                                            face.mIndices[k], " out of range (", mesh.mNumVertices,
                                            " vertices)"));
      }
    }
  }
  if (mesh.mNumBones > kMaxBones) {
    return Invalid(source,
                   absl::StrCat(field, " has ", mesh.mNumBones, " bones, more than ", kMaxBones));
  }
  return absl::OkStatus();
}

// Adds mesh m as glTF mesh m (its skin, when it has bones, as a skin whose index `skin` receives).
absl::Status AddMesh(const aiMesh& mesh, const std::string& field, const NodeTable& nodes,
                     GltfBufferWriter& buffer, tinygltf::Model& model, int* skin,
                     absl::string_view source) {
  GALLOP_RETURN_IF_ERROR(CheckMesh(mesh, field, source));
  const unsigned n = mesh.mNumVertices;
  std::vector<float> positions(3 * static_cast<size_t>(n));
  for (unsigned v = 0; v < n; ++v) {
    positions[3 * v] = mesh.mVertices[v].x;
    positions[3 * v + 1] = mesh.mVertices[v].y;
    positions[3 * v + 2] = mesh.mVertices[v].z;
  }
  std::vector<uint32_t> indices(3 * static_cast<size_t>(mesh.mNumFaces));
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    for (unsigned k = 0; k < 3; ++k) indices[3 * f + k] = mesh.mFaces[f].mIndices[k];
  }
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = buffer.AddFloats(positions, TINYGLTF_TYPE_VEC3);
  primitive.indices = buffer.AddUint32(indices);
  *skin = -1;
  if (mesh.mNumBones > 0) {
    if (mesh.mBones == nullptr) return Invalid(source, absl::StrCat(field, ".bones is missing"));
    tinygltf::Skin out;
    std::vector<float> inverse_bind;
    // Per vertex, its (bone, weight) pairs of non-zero weight, in bone order.
    std::vector<std::vector<std::pair<uint16_t, float>>> influences(n);
    size_t most = 1;
    for (unsigned b = 0; b < mesh.mNumBones; ++b) {
      const aiBone* bone = mesh.mBones[b];
      const std::string bone_field = absl::StrCat(field, ".bones[", b, "]");
      if (bone == nullptr) return Invalid(source, absl::StrCat(bone_field, " is missing"));
      const auto node = nodes.by_name.find(bone->mName.C_Str());
      if (node == nodes.by_name.end()) {
        return Invalid(source, absl::StrCat(bone_field, ".name '", bone->mName.C_Str(),
                                            "' is the name of no node"));
      }
      out.joints.push_back(node->second);
      if (!Finite(bone->mOffsetMatrix)) {
        return Invalid(source, absl::StrCat(bone_field, ".offsetMatrix is not finite"));
      }
      for (unsigned c = 0; c < 4; ++c) {  // glTF matrices are column-major
        for (unsigned r = 0; r < 4; ++r) inverse_bind.push_back(bone->mOffsetMatrix[r][c]);
      }
      if (bone->mNumWeights > 0 && bone->mWeights == nullptr) {
        return Invalid(source, absl::StrCat(bone_field, ".weights is missing"));
      }
      for (unsigned w = 0; w < bone->mNumWeights; ++w) {
        const aiVertexWeight& weight = bone->mWeights[w];
        if (weight.mVertexId >= n) {
          return Invalid(source,
                         absl::StrCat(bone_field, ".weights[", w, "]: vertex ", weight.mVertexId,
                                      " out of range (", n, " vertices)"));
        }
        if (!std::isfinite(weight.mWeight)) {
          return Invalid(source, absl::StrCat(bone_field, ".weights[", w, "] is not finite"));
        }
        if (weight.mWeight == 0) continue;
        influences[weight.mVertexId].emplace_back(static_cast<uint16_t>(b), weight.mWeight);
        most = std::max(most, influences[weight.mVertexId].size());
      }
    }
    out.inverseBindMatrices = buffer.AddFloats(inverse_bind, TINYGLTF_TYPE_MAT4);
    // As many JOINTS_n/WEIGHTS_n sets as the most influenced vertex needs, unused slots 0.
    for (size_t set = 0; 4 * set < most; ++set) {
      std::vector<uint16_t> joints(4 * static_cast<size_t>(n), 0);
      std::vector<float> weights(4 * static_cast<size_t>(n), 0);
      for (unsigned v = 0; v < n; ++v) {
        for (size_t k = 4 * set; k < std::min(influences[v].size(), 4 * set + 4); ++k) {
          joints[4 * v + k % 4] = influences[v][k].first;
          weights[4 * v + k % 4] = influences[v][k].second;
        }
      }
      primitive.attributes[absl::StrCat("JOINTS_", set)] = buffer.AddJoints(joints);
      primitive.attributes[absl::StrCat("WEIGHTS_", set)] =
          buffer.AddFloats(weights, TINYGLTF_TYPE_VEC4);
    }
    model.skins.push_back(std::move(out));
    *skin = static_cast<int>(model.skins.size() - 1);
  }
  tinygltf::Mesh out;
  out.name = mesh.mName.C_Str();
  out.primitives.push_back(std::move(primitive));
  model.meshes.push_back(std::move(out));
  return absl::OkStatus();
}

// Key times in seconds, checked finite and not decreasing.
template <typename Key>
absl::StatusOr<std::vector<float>> KeyTimes(const Key* keys, unsigned count, double ticks,
                                            const std::string& field, absl::string_view source) {
  if (keys == nullptr) return Invalid(source, absl::StrCat(field, " is missing"));
  std::vector<float> times(count);
  for (unsigned k = 0; k < count; ++k) {
    const double t = keys[k].mTime / ticks;
    if (!std::isfinite(t) || !Finite(keys[k].mValue)) {
      return Invalid(source, absl::StrCat(field, "[", k, "] is not finite"));
    }
    times[k] = static_cast<float>(t);
    if (k > 0 && keys[k].mTime < keys[k - 1].mTime) {
      return Invalid(source,
                     absl::StrCat(field, "[", k, "] at ", keys[k].mTime, " ticks comes before key ",
                                  k - 1, " at ", keys[k - 1].mTime));
    }
  }
  return times;
}

// A key's value as glTF stores it: x, y, z, and w last for a quaternion.
void AppendValue(const aiVector3D& v, std::vector<float>& out) {
  out.insert(out.end(), {v.x, v.y, v.z});
}
void AppendValue(const aiQuaternion& q, std::vector<float>& out) {
  out.insert(out.end(), {q.x, q.y, q.z, q.w});
}

void AddChannel(tinygltf::Animation& animation, GltfBufferWriter& buffer, int node,
                const std::string& path, const std::vector<float>& times,
                const std::vector<float>& values) {
  tinygltf::AnimationSampler sampler;
  sampler.input = buffer.AddFloats(times, TINYGLTF_TYPE_SCALAR);
  sampler.output =
      buffer.AddFloats(values, path == "rotation" ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3);
  sampler.interpolation = "LINEAR";
  animation.samplers.push_back(std::move(sampler));
  tinygltf::AnimationChannel channel;
  channel.sampler = static_cast<int>(animation.samplers.size() - 1);
  channel.target_node = node;
  channel.target_path = path;
  animation.channels.push_back(std::move(channel));
}

// Adds scene.mAnimations[a]; marks the nodes it moves in `animated`.
absl::Status AddAnimation(const aiAnimation& in, int a, const NodeTable& nodes,
                          GltfBufferWriter& buffer, tinygltf::Model& model,
                          std::vector<bool>& animated, int64_t& values, int64_t max_values,
                          absl::string_view source) {
  const std::string field = absl::StrCat("animations[", a, "]");
  if (in.mNumMorphMeshChannels > 0 || in.mNumMeshChannels > 0) {
    return Invalid(source, absl::StrCat(field, " '", in.mName.C_Str(), "' animates ",
                                        in.mNumMorphMeshChannels > 0 ? "blend shapes" : "meshes",
                                        ", which is not supported (skeletal and node animation "
                                        "only)"));
  }
  if (!(in.mTicksPerSecond > 0) || !std::isfinite(in.mTicksPerSecond)) {
    return Invalid(source, absl::StrCat(field, ".ticksPerSecond ", in.mTicksPerSecond,
                                        ", expected > 0 and finite"));
  }
  if (in.mNumChannels > 0 && in.mChannels == nullptr) {
    return Invalid(source, absl::StrCat(field, ".channels is missing"));
  }
  tinygltf::Animation out;
  out.name = in.mName.C_Str();
  for (unsigned c = 0; c < in.mNumChannels; ++c) {
    const aiNodeAnim* ch = in.mChannels[c];
    const std::string ch_field = absl::StrCat(field, ".channels[", c, "]");
    if (ch == nullptr) return Invalid(source, absl::StrCat(ch_field, " is missing"));
    const auto node = nodes.by_name.find(ch->mNodeName.C_Str());
    if (node == nodes.by_name.end()) {
      return Invalid(source, absl::StrCat(ch_field, ".nodeName '", ch->mNodeName.C_Str(),
                                          "' is the name of no node"));
    }
    if (ch->mNumPositionKeys + ch->mNumRotationKeys + ch->mNumScalingKeys == 0) {
      return Invalid(source, absl::StrCat(ch_field, " has no keys"));
    }
    values += 4 * (int64_t{ch->mNumPositionKeys} + ch->mNumRotationKeys + ch->mNumScalingKeys);
    if (values > max_values) {
      return absl::ResourceExhaustedError(
          absl::StrCat(source, ": ", ch_field, ": the scene's values exceed ", max_values));
    }
    animated[node->second] = true;
    const auto add = [&](const auto* keys, unsigned count, const char* name,
                         const char* path) -> absl::Status {
      if (count == 0) return absl::OkStatus();
      GALLOP_ASSIGN_OR_RETURN(
          const std::vector<float> times,
          KeyTimes(keys, count, in.mTicksPerSecond, absl::StrCat(ch_field, ".", name), source));
      std::vector<float> v;
      for (unsigned k = 0; k < count; ++k) AppendValue(keys[k].mValue, v);
      AddChannel(out, buffer, node->second, path, times, v);
      return absl::OkStatus();
    };
    GALLOP_RETURN_IF_ERROR(
        add(ch->mPositionKeys, ch->mNumPositionKeys, "positionKeys", "translation"));
    GALLOP_RETURN_IF_ERROR(
        add(ch->mRotationKeys, ch->mNumRotationKeys, "rotationKeys", "rotation"));
    GALLOP_RETURN_IF_ERROR(add(ch->mScalingKeys, ch->mNumScalingKeys, "scalingKeys", "scale"));
  }
  model.animations.push_back(std::move(out));
  return absl::OkStatus();
}

// The node's rest transform: a matrix, or for a node a channel animates (glTF animates TRS
// only) its decomposition, whose shear, if any, is lost.
void SetTransform(const aiMatrix4x4& m, bool animated, tinygltf::Node& node) {
  if (!animated) {
    node.matrix.resize(16);
    for (unsigned c = 0; c < 4; ++c) {
      for (unsigned r = 0; r < 4; ++r) node.matrix[4 * c + r] = m[r][c];
    }
    return;
  }
  aiVector3D scale;
  aiQuaternion rotation;
  aiVector3D translation;
  m.Decompose(scale, rotation, translation);
  node.translation = {translation.x, translation.y, translation.z};
  node.rotation = {rotation.x, rotation.y, rotation.z, rotation.w};
  node.scale = {scale.x, scale.y, scale.z};
}

}  // namespace

absl::StatusOr<tinygltf::Model> AssimpSceneToGltfModel(const aiScene& scene,
                                                       absl::string_view source,
                                                       int64_t max_values) {
  if (scene.mRootNode == nullptr) return Invalid(source, "the scene has no root node");
  if (scene.mNumMeshes > 0 && scene.mMeshes == nullptr) return Invalid(source, "meshes is missing");
  if (scene.mNumAnimations > 0 && scene.mAnimations == nullptr) {
    return Invalid(source, "animations is missing");
  }
  const NodeTable nodes = FlattenNodes(scene.mRootNode);
  tinygltf::Model model;
  model.asset.version = "2.0";
  GltfBufferWriter buffer(model);

  // Meshes a node draws, in mesh order, as glTF meshes; mesh_of[m] is aiMesh m's glTF mesh.
  std::vector<int> mesh_of(scene.mNumMeshes, -1);
  std::vector<int> skin_of(scene.mNumMeshes, -1);
  int64_t values = 0;
  for (size_t i = 0; i < nodes.nodes.size(); ++i) {
    const aiNode& node = *nodes.nodes[i];
    if (!Finite(node.mTransformation)) {
      return Invalid(source,
                     absl::StrCat("node '", node.mName.C_Str(), "'.transformation is not finite"));
    }
    if (node.mNumMeshes > 0 && node.mMeshes == nullptr) {
      return Invalid(source, absl::StrCat("node '", node.mName.C_Str(), "'.meshes is missing"));
    }
    for (unsigned k = 0; k < node.mNumMeshes; ++k) {
      const unsigned m = node.mMeshes[k];
      if (m >= scene.mNumMeshes || scene.mMeshes[m] == nullptr) {
        return Invalid(source,
                       absl::StrCat("node '", node.mName.C_Str(), "'.meshes[", k, "]: mesh ", m,
                                    " out of range (", scene.mNumMeshes, " meshes)"));
      }
      if (mesh_of[m] >= 0) continue;
      const aiMesh& mesh = *scene.mMeshes[m];
      values += 3 * int64_t{mesh.mNumVertices};
      for (unsigned b = 0; b < mesh.mNumBones && mesh.mBones != nullptr; ++b) {
        if (mesh.mBones[b] != nullptr) values += 2 * int64_t{mesh.mBones[b]->mNumWeights} + 16;
      }
      if (values > max_values) {
        return absl::ResourceExhaustedError(
            absl::StrCat(source, ": meshes[", m, "]: the scene's values exceed ", max_values));
      }
      GALLOP_RETURN_IF_ERROR(AddMesh(mesh, absl::StrCat("meshes[", m, "]"), nodes, buffer, model,
                                     &skin_of[m], source));
      mesh_of[m] = static_cast<int>(model.meshes.size() - 1);
    }
  }
  if (model.meshes.empty()) {
    return Invalid(source,
                   absl::StrCat("no node draws a triangle mesh (", scene.mNumMeshes, " meshes)"));
  }

  std::vector<bool> animated(nodes.nodes.size(), false);
  for (unsigned a = 0; a < scene.mNumAnimations; ++a) {
    if (scene.mAnimations[a] == nullptr) {
      return Invalid(source, absl::StrCat("animations[", a, "] is missing"));
    }
    GALLOP_RETURN_IF_ERROR(AddAnimation(*scene.mAnimations[a], static_cast<int>(a), nodes, buffer,
                                        model, animated, values, max_values, source));
  }

  // glTF nodes: aiNode i is node i; a node drawing several meshes draws them through children
  // appended after the tree, one per mesh.
  std::map<const aiNode*, int> index;
  for (size_t i = 0; i < nodes.nodes.size(); ++i) index[nodes.nodes[i]] = static_cast<int>(i);
  model.nodes.resize(nodes.nodes.size());
  for (size_t i = 0; i < nodes.nodes.size(); ++i) {
    const aiNode& in = *nodes.nodes[i];
    tinygltf::Node& out = model.nodes[i];
    out.name = in.mName.C_Str();
    SetTransform(in.mTransformation, animated[i], out);
    for (unsigned c = 0; c < in.mNumChildren; ++c) {
      if (in.mChildren[c] != nullptr) model.nodes[i].children.push_back(index[in.mChildren[c]]);
    }
  }
  for (size_t i = 0; i < nodes.nodes.size(); ++i) {
    const aiNode& in = *nodes.nodes[i];
    for (unsigned k = 0; k < in.mNumMeshes; ++k) {
      const unsigned m = in.mMeshes[k];
      tinygltf::Node drawer;
      drawer.mesh = mesh_of[m];
      drawer.skin = skin_of[m];
      if (in.mNumMeshes > 1) {
        model.nodes.push_back(drawer);
        model.nodes[i].children.push_back(static_cast<int>(model.nodes.size() - 1));
      } else {
        model.nodes[i].mesh = drawer.mesh;
        model.nodes[i].skin = drawer.skin;
      }
    }
  }
  model.scenes.emplace_back();
  model.scenes[0].nodes = {0};
  model.defaultScene = 0;
  return model;
}

}  // namespace gallop
