#include "core/io/gltf_scene.h"

#include <limits>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/gltf_accessor.h"
#include "core/io/gltf_draco.h"
#include "core/io/tinygltf.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

constexpr char kDracoExtension[] = "KHR_draco_mesh_compression";
// More vertices than this in one scene are refused: positions of all frames are held as float32.
constexpr int64_t kMaxVertices = std::numeric_limits<int32_t>::max() / 4;

absl::Status Invalid(absl::string_view source, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(source, ": ", what));
}

bool InRange(int index, size_t size) { return index >= 0 && static_cast<size_t>(index) < size; }

absl::Status CheckHierarchy(const tinygltf::Model& model, absl::string_view source,
                            GltfScene* scene) {
  const size_t n = model.nodes.size();
  scene->parent.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = 0; k < model.nodes[i].children.size(); ++k) {
      const int c = model.nodes[i].children[k];
      const std::string field = absl::StrCat("nodes[", i, "].children[", k, "]");
      if (!InRange(c, n)) {
        return Invalid(source,
                       absl::StrCat(field, ": node ", c, " out of range (file has ", n, ")"));
      }
      if (scene->parent[c] != -1 || static_cast<size_t>(c) == i) {
        return Invalid(source, absl::StrCat(field, ": nodes[", c, "] already has a parent"));
      }
      scene->parent[c] = static_cast<int>(i);
    }
  }
  // Parents before children: depth-first from the roots. A node in a cycle is never reached.
  scene->reached.assign(n, false);
  std::vector<int> stack;
  for (size_t i = n; i-- > 0;) {
    if (scene->parent[i] == -1) stack.push_back(static_cast<int>(i));
  }
  while (!stack.empty()) {
    const int node = stack.back();
    stack.pop_back();
    scene->reached[node] = true;
    scene->order.push_back(node);
    const std::vector<int>& children = model.nodes[node].children;
    for (size_t k = children.size(); k-- > 0;) stack.push_back(children[k]);
  }
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = model.nodes[i];
    const auto check = [&](const std::vector<double>& v, absl::string_view name,
                           size_t want) -> absl::Status {
      if (!v.empty() && v.size() != want) {
        return Invalid(source, absl::StrCat("nodes[", i, "].", name, " has ", v.size(),
                                            " values, expected ", want));
      }
      return absl::OkStatus();
    };
    GALLOP_RETURN_IF_ERROR(check(node.translation, "translation", 3));
    GALLOP_RETURN_IF_ERROR(check(node.rotation, "rotation", 4));
    GALLOP_RETURN_IF_ERROR(check(node.scale, "scale", 3));
    GALLOP_RETURN_IF_ERROR(check(node.matrix, "matrix", 16));
  }
  return absl::OkStatus();
}

absl::StatusOr<GltfSkin> GatherSkin(const tinygltf::Model& model, int index,
                                    absl::string_view source, const GltfScene& scene) {
  const tinygltf::Skin& skin = model.skins[index];
  const std::string field = absl::StrCat("skins[", index, "]");
  if (skin.joints.empty()) return Invalid(source, absl::StrCat(field, ".joints is empty"));
  GltfSkin out;
  for (size_t j = 0; j < skin.joints.size(); ++j) {
    const int node = skin.joints[j];
    if (!InRange(node, model.nodes.size())) {
      return Invalid(source, absl::StrCat(field, ".joints[", j, "]: node ", node,
                                          " out of range (file has ", model.nodes.size(), ")"));
    }
    if (!scene.reached[node]) {
      return Invalid(source, absl::StrCat(field, ".joints[", j, "]: nodes[", node,
                                          "] is in a cycle of children"));
    }
    out.joints.push_back(node);
  }
  out.inverse_bind.assign(skin.joints.size(), Eigen::Matrix4d::Identity());
  if (skin.inverseBindMatrices >= 0) {
    const std::string use = field + ".inverseBindMatrices";
    GALLOP_ASSIGN_OR_RETURN(
        const std::vector<float> m,
        ReadFloatAccessor(model, skin.inverseBindMatrices, 16, false, {source, use}));
    if (m.size() / 16 < skin.joints.size()) {
      return Invalid(source, absl::StrCat(use, ": ", m.size() / 16, " matrices for ",
                                          skin.joints.size(), " joints"));
    }
    for (size_t j = 0; j < skin.joints.size(); ++j) {
      // Column-major, as glTF stores them.
      out.inverse_bind[j] = Eigen::Map<const Eigen::Matrix4f>(m.data() + 16 * j).cast<double>();
    }
  }
  return out;
}

// The glTF attribute sets JOINTS_n/WEIGHTS_n present, n = 0, 1, ...
int JointSets(const std::map<std::string, int>& attributes) {
  int n = 0;
  while (attributes.count(absl::StrCat("JOINTS_", n)) &&
         attributes.count(absl::StrCat("WEIGHTS_", n)))
    ++n;
  return n;
}

absl::Status CheckCount(absl::string_view source, const std::string& field, size_t values,
                        int components, int num_vertices) {
  if (values != static_cast<size_t>(num_vertices) * components) {
    return Invalid(source, absl::StrCat(field, ": ", values / components,
                                        " elements, POSITION has ", num_vertices));
  }
  return absl::OkStatus();
}

// Reads the geometry of one primitive from its accessors or its Draco bitstream.
absl::Status ReadPrimitive(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                           const std::string& where, absl::string_view source, int joint_sets,
                           GltfPrimitive* out) {
  std::vector<uint32_t> indices;
  const auto draco = primitive.extensions.find(kDracoExtension);
  if (draco != primitive.extensions.end()) {
    if (!primitive.targets.empty()) {
      return Invalid(source, absl::StrCat(where, ".targets: morph targets of a ", kDracoExtension,
                                          " primitive are not supported"));
    }
    const tinygltf::Value& ext = draco->second;
    const tinygltf::Value& view = ext.Get("bufferView");
    const tinygltf::Value& attributes = ext.Get("attributes");
    if (!view.IsInt() || !attributes.IsObject()) {
      return Invalid(source,
                     absl::StrCat(where, ".extensions.", kDracoExtension,
                                  ": needs an integer bufferView and an attributes object"));
    }
    std::map<std::string, int> ids;
    std::map<std::string, int> components = {{"POSITION", 3}};
    for (int s = 0; s < joint_sets; ++s) {
      components[absl::StrCat("JOINTS_", s)] = 4;
      components[absl::StrCat("WEIGHTS_", s)] = 4;
    }
    for (const std::string& key : attributes.Keys()) {
      const tinygltf::Value& id = attributes.Get(key);
      if (!id.IsInt()) {
        return Invalid(source, absl::StrCat(where, ".extensions.", kDracoExtension, ".attributes.",
                                            key, " is not an integer"));
      }
      ids[key] = id.Get<int>();
    }
    for (const auto& [name, n] : components) {
      if (!ids.count(name)) {
        return Invalid(source, absl::StrCat(where, ".extensions.", kDracoExtension, ".attributes.",
                                            name, " is missing"));
      }
    }
    GALLOP_ASSIGN_OR_RETURN(
        const absl::string_view bytes,
        BufferViewBytes(model, view.Get<int>(),
                        {source, absl::StrCat(where, ".extensions.", kDracoExtension)}));
    absl::StatusOr<DracoPrimitive> decoded =
        DecodeDracoPrimitive(bytes, ids, components, absl::StrCat(source, ": ", where));
    if (!decoded.ok()) return decoded.status();
    out->num_vertices = decoded->num_points;
    out->positions = std::move(decoded->attributes["POSITION"]);
    indices = std::move(decoded->indices);
    for (int s = 0; s < joint_sets; ++s) {
      const std::vector<float>& j = decoded->attributes[absl::StrCat("JOINTS_", s)];
      std::vector<uint32_t> joints(j.size());
      for (size_t k = 0; k < j.size(); ++k) {
        if (!(j[k] >= 0 && j[k] < 65536.0f) ||
            j[k] != static_cast<float>(static_cast<uint32_t>(j[k]))) {
          return Invalid(source, absl::StrCat(where, ": Draco JOINTS_", s, " of point ", k / 4,
                                              " is not a joint index: ", j[k]));
        }
        joints[k] = static_cast<uint32_t>(j[k]);
      }
      out->joints.push_back(std::move(joints));
      out->weights.push_back(std::move(decoded->attributes[absl::StrCat("WEIGHTS_", s)]));
    }
  } else {
    const auto position = primitive.attributes.find("POSITION");
    if (position == primitive.attributes.end()) {
      return Invalid(source, absl::StrCat(where, ".attributes has no POSITION"));
    }
    GALLOP_ASSIGN_OR_RETURN(out->positions,
                            ReadFloatAccessor(model, position->second, 3, false,
                                              {source, where + ".attributes.POSITION"}));
    if (out->positions.size() / 3 > static_cast<size_t>(kMaxVertices)) {
      return Invalid(source, absl::StrCat(where, ".attributes.POSITION: too many vertices"));
    }
    out->num_vertices = static_cast<int>(out->positions.size() / 3);
    for (int s = 0; s < joint_sets; ++s) {
      for (const char* name : {"JOINTS_", "WEIGHTS_"}) {
        const std::string key = absl::StrCat(name, s);
        const std::string field = absl::StrCat(where, ".attributes.", key);
        const int accessor = primitive.attributes.at(key);
        if (name[0] == 'J') {
          GALLOP_ASSIGN_OR_RETURN(std::vector<uint32_t> joints,
                                  ReadUintAccessor(model, accessor, 4, {source, field}));
          GALLOP_RETURN_IF_ERROR(CheckCount(source, field, joints.size(), 4, out->num_vertices));
          out->joints.push_back(std::move(joints));
        } else {
          GALLOP_ASSIGN_OR_RETURN(std::vector<float> weights,
                                  ReadFloatAccessor(model, accessor, 4, true, {source, field}));
          GALLOP_RETURN_IF_ERROR(CheckCount(source, field, weights.size(), 4, out->num_vertices));
          out->weights.push_back(std::move(weights));
        }
      }
    }
    for (size_t t = 0; t < primitive.targets.size(); ++t) {
      const std::string field = absl::StrCat(where, ".targets[", t, "].POSITION");
      const auto delta = primitive.targets[t].find("POSITION");
      if (delta == primitive.targets[t].end()) {
        // A target that moves only normals or colours displaces no position.
        out->targets.emplace_back();
        continue;
      }
      GALLOP_ASSIGN_OR_RETURN(std::vector<float> d,
                              ReadFloatAccessor(model, delta->second, 3, true, {source, field}));
      GALLOP_RETURN_IF_ERROR(CheckCount(source, field, d.size(), 3, out->num_vertices));
      out->targets.push_back(std::move(d));
    }
    if (primitive.indices >= 0) {
      GALLOP_ASSIGN_OR_RETURN(
          indices, ReadUintAccessor(model, primitive.indices, 1, {source, where + ".indices"}));
    } else {
      indices.resize(out->num_vertices);
      for (int v = 0; v < out->num_vertices; ++v) indices[v] = static_cast<uint32_t>(v);
    }
  }
  const std::string index_field = where + ".indices";
  if (indices.size() % 3 != 0) {
    return Invalid(
        source, absl::StrCat(index_field, ": ", indices.size(), " indices, not a multiple of 3"));
  }
  for (size_t k = 0; k < indices.size(); ++k) {
    if (indices[k] >= static_cast<uint32_t>(out->num_vertices)) {
      return Invalid(source, absl::StrCat(index_field, "[", k, "]: vertex ", indices[k],
                                          " out of range (", out->num_vertices, " vertices)"));
    }
  }
  out->indices = std::move(indices);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<GltfScene> GatherGltfScene(const tinygltf::Model& model, absl::string_view source,
                                          int64_t max_values) {
  GltfScene scene;
  GALLOP_RETURN_IF_ERROR(CheckHierarchy(model, source, &scene));
  const size_t n = model.nodes.size();
  scene.morph_targets.assign(n, 0);
  scene.default_weights.assign(n, {});
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = model.nodes[i];
    if (node.mesh < 0) continue;
    if (!InRange(node.mesh, model.meshes.size())) {
      return Invalid(source, absl::StrCat("nodes[", i, "].mesh ", node.mesh,
                                          " out of range (file has ", model.meshes.size(), ")"));
    }
    const tinygltf::Mesh& mesh = model.meshes[node.mesh];
    const size_t targets = mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size();
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      if (mesh.primitives[p].targets.size() != targets) {
        return Invalid(source, absl::StrCat("meshes[", node.mesh, "].primitives[", p,
                                            "].targets: ", mesh.primitives[p].targets.size(),
                                            " morph targets, primitives[0] has ", targets));
      }
    }
    scene.morph_targets[i] = static_cast<int>(targets);
    const std::vector<double>& weights = !node.weights.empty() ? node.weights : mesh.weights;
    if (!weights.empty() && weights.size() != targets) {
      return Invalid(
          source,
          absl::StrCat(!node.weights.empty() ? absl::StrCat("nodes[", i, "].weights")
                                             : absl::StrCat("meshes[", node.mesh, "].weights"),
                       ": ", weights.size(), " weights for ", targets, " morph targets"));
    }
    scene.default_weights[i] = weights.empty() ? std::vector<double>(targets, 0.0) : weights;
  }

  // The scene's root nodes, depth-first.
  std::vector<int> roots;
  std::string roots_field;
  const int chosen = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
  if (chosen >= 0) {
    if (!InRange(chosen, model.scenes.size())) {
      return Invalid(source, absl::StrCat("scene ", chosen, " out of range (file has ",
                                          model.scenes.size(), ")"));
    }
    roots = model.scenes[chosen].nodes;
    roots_field = absl::StrCat("scenes[", chosen, "].nodes");
    for (size_t k = 0; k < roots.size(); ++k) {
      if (!InRange(roots[k], n)) {
        return Invalid(source, absl::StrCat(roots_field, "[", k, "]: node ", roots[k],
                                            " out of range (file has ", n, ")"));
      }
      if (scene.parent[roots[k]] != -1) {
        return Invalid(source, absl::StrCat(roots_field, "[", k, "]: nodes[", roots[k],
                                            "] is not a root node"));
      }
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      if (scene.parent[i] == -1) roots.push_back(static_cast<int>(i));
    }
  }
  std::vector<bool> seen(n, false);
  std::vector<int> stack(roots.rbegin(), roots.rend());
  int64_t total_vertices = 0;
  int64_t total_triangles = 0;
  int64_t total_values = 0;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    if (seen[i])
      return Invalid(source, absl::StrCat(roots_field, ": nodes[", i, "] is listed twice"));
    seen[i] = true;
    const tinygltf::Node& node = model.nodes[i];
    for (size_t k = node.children.size(); k-- > 0;) stack.push_back(node.children[k]);
    if (node.mesh < 0) continue;
    if (node.skin >= 0 && !InRange(node.skin, model.skins.size())) {
      return Invalid(source, absl::StrCat("nodes[", i, "].skin ", node.skin,
                                          " out of range (file has ", model.skins.size(), ")"));
    }
    if (node.skin >= 0 && !scene.skins.count(node.skin)) {
      GALLOP_ASSIGN_OR_RETURN(GltfSkin skin, GatherSkin(model, node.skin, source, scene));
      scene.skins.emplace(node.skin, std::move(skin));
    }
    const tinygltf::Mesh& mesh = model.meshes[node.mesh];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& primitive = mesh.primitives[p];
      const std::string where = absl::StrCat("meshes[", node.mesh, "].primitives[", p, "]");
      if (primitive.mode != TINYGLTF_MODE_TRIANGLES) {
        return Invalid(source, absl::StrCat(where, ".mode ", primitive.mode,
                                            ": only triangles (mode 4) are read"));
      }
      int joint_sets = 0;
      if (node.skin >= 0) {
        joint_sets = JointSets(primitive.attributes);
        if (joint_sets == 0) {
          return Invalid(
              source, absl::StrCat(where, ": nodes[", i,
                                   "] is skinned but the primitive has no JOINTS_0 and WEIGHTS_0"));
        }
      }
      GltfPrimitive out;
      out.node = i;
      out.skin = node.skin;
      GALLOP_RETURN_IF_ERROR(ReadPrimitive(model, primitive, where, source, joint_sets, &out));
      if (node.skin >= 0) {
        const size_t joints = scene.skins.at(node.skin).joints.size();
        for (size_t s = 0; s < out.joints.size(); ++s) {
          for (size_t k = 0; k < out.joints[s].size(); ++k) {
            if (out.joints[s][k] >= joints && out.weights[s][k] != 0.0f) {
              return Invalid(source, absl::StrCat(where, ".attributes.JOINTS_", s, ": vertex ",
                                                  k / 4, " names joint ", out.joints[s][k],
                                                  ", skins[", node.skin, "] has ", joints));
            }
            // A slot of weight 0 (often padding) contributes nothing; point it at joint 0.
            if (out.joints[s][k] >= joints) out.joints[s][k] = 0;
          }
        }
      }
      total_values += static_cast<int64_t>(out.positions.size());
      for (const auto& t : out.targets) total_values += static_cast<int64_t>(t.size());
      for (const auto& j : out.joints) total_values += 2 * static_cast<int64_t>(j.size());
      if (total_values > max_values) {
        return absl::ResourceExhaustedError(absl::StrCat(
            source, ": ", where, ": the scene's vertex data exceed ", max_values, " values"));
      }
      total_vertices += out.num_vertices;
      total_triangles += static_cast<int64_t>(out.indices.size() / 3);
      if (total_vertices > kMaxVertices || total_triangles > kMaxVertices) {
        return Invalid(source, absl::StrCat(where, ": the scene exceeds ", kMaxVertices,
                                            " vertices or triangles"));
      }
      out.first_vertex = static_cast<int>(total_vertices - out.num_vertices);
      scene.primitives.push_back(std::move(out));
    }
  }
  if (total_triangles == 0) {
    return Invalid(source, "the scene has no triangle primitive");
  }
  scene.num_vertices = static_cast<int>(total_vertices);
  scene.triangles.resize(total_triangles, 3);
  int64_t row = 0;
  for (const GltfPrimitive& p : scene.primitives) {
    for (size_t k = 0; k < p.indices.size(); k += 3, ++row) {
      for (int c = 0; c < 3; ++c) {
        scene.triangles(row, c) = p.first_vertex + static_cast<int32_t>(p.indices[k + c]);
      }
    }
  }
  return scene;
}

}  // namespace gallop
