// Builds small glTF models in memory (tinygltf's structures, written with tinygltf's writer) for
// the glTF reader's tests and the fuzz corpus: one buffer that accessors append to.
#ifndef GALLOP_TESTS_CORE_IO_GLTF_BUILDER_H_
#define GALLOP_TESTS_CORE_IO_GLTF_BUILDER_H_

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/gltf_buffer.h"
#include "core/io/tinygltf.h"
#include "core/types.h"

namespace gallop::testing {

class GltfBuilder {
 public:
  GltfBuilder() {
    model_.asset.version = "2.0";
    model_.buffers.emplace_back();
  }

  tinygltf::Model& model() { return model_; }

  // A new buffer view + accessor holding `values` (GltfBufferWriter); returns the accessor index.
  int AddFloats(const std::vector<float>& values, int type) {
    return GltfBufferWriter(model_).AddFloats(values, type);
  }
  int AddUint32(const std::vector<uint32_t>& values) {
    return GltfBufferWriter(model_).AddUint32(values);
  }
  int AddJoints(const std::vector<uint16_t>& values) {
    return GltfBufferWriter(model_).AddJoints(values);
  }
  // A buffer view of raw bytes (a Draco bitstream); returns the view index.
  int AddView(const void* data, size_t bytes) {
    return GltfBufferWriter(model_).AddView(data, bytes);
  }

  // Adds a mesh of one triangle primitive over `positions` (3 per vertex) and `indices`, and a
  // node drawing it; returns the node index. The node is a root of scene 0.
  int AddMeshNode(const std::vector<float>& positions, const std::vector<uint32_t>& indices) {
    tinygltf::Primitive primitive;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    primitive.attributes["POSITION"] = AddFloats(positions, TINYGLTF_TYPE_VEC3);
    primitive.indices = AddUint32(indices);
    tinygltf::Mesh mesh;
    mesh.primitives.push_back(primitive);
    model_.meshes.push_back(mesh);
    tinygltf::Node node;
    node.mesh = static_cast<int>(model_.meshes.size() - 1);
    return AddRootNode(node);
  }

  int AddRootNode(const tinygltf::Node& node) {
    model_.nodes.push_back(node);
    const int index = static_cast<int>(model_.nodes.size() - 1);
    if (model_.scenes.empty()) {
      model_.scenes.emplace_back();
      model_.defaultScene = 0;
    }
    model_.scenes[0].nodes.push_back(index);
    return index;
  }

  // Adds a channel animating `path` of `node` in animation `animation` (created as needed,
  // named `name`) with keyframe `times` and `values`.
  void AddChannel(int animation, const std::string& name, int node, const std::string& path,
                  const std::vector<float>& times, const std::vector<float>& values,
                  const std::string& interpolation = "LINEAR") {
    if (static_cast<int>(model_.animations.size()) <= animation) {
      model_.animations.resize(animation + 1);
    }
    tinygltf::Animation& a = model_.animations[animation];
    a.name = name;
    tinygltf::AnimationSampler sampler;
    sampler.input = AddFloats(times, TINYGLTF_TYPE_SCALAR);
    const int type = path == "rotation"  ? TINYGLTF_TYPE_VEC4
                     : path == "weights" ? TINYGLTF_TYPE_SCALAR
                                         : TINYGLTF_TYPE_VEC3;
    sampler.output = AddFloats(values, type);
    sampler.interpolation = interpolation;
    a.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(a.samplers.size() - 1);
    channel.target_node = node;
    channel.target_path = path;
    a.channels.push_back(channel);
  }

  // Writes the model; `binary` for .glb, else .gltf with the buffer in a .bin beside it
  // (`embed` puts it in a data: URI instead).
  bool Write(const std::filesystem::path& file, bool binary, bool embed = false) {
    if (!binary && !embed) model_.buffers[0].uri = file.stem().string() + ".bin";
    tinygltf::TinyGLTF writer;
    return writer.WriteGltfSceneToFile(&model_, file.string(), false, binary || embed, true,
                                       binary);
  }

  // The file's bytes, .glb or .gltf with the buffer in a data: URI.
  std::string Bytes(bool binary) {
    std::ostringstream out;
    tinygltf::TinyGLTF writer;
    writer.WriteGltfSceneToStream(&model_, out, false, binary);
    return out.str();
  }

 private:
  tinygltf::Model model_;
};

// `mesh` as a morph-target animation: frame 0 is the bind pose, frame p > 0 a morph target
// (its displacement from frame 0) that a STEP weights channel named `name` turns fully on at
// p / fps seconds. Evaluated, it gives frame 0 + (frame p - frame 0), which is frame p exactly
// when the coordinates are multiples of a power of two that float subtraction keeps exact.
inline GltfBuilder MorphTargetFile(const DeformingMesh& mesh, float fps, const std::string& name) {
  GltfBuilder b;
  const float* base = mesh.frame(0).data();
  const size_t n = 3 * static_cast<size_t>(mesh.num_vertices());
  std::vector<uint32_t> indices;
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(mesh.triangles()(t, k)));
  }
  const int node = b.AddMeshNode(std::vector<float>(base, base + n), indices);
  for (int p = 1; p < mesh.num_frames(); ++p) {
    const float* frame = mesh.frame(p).data();
    std::vector<float> delta(n);
    for (size_t k = 0; k < n; ++k) delta[k] = frame[k] - base[k];
    b.model().meshes[0].primitives[0].targets.push_back(
        {{"POSITION", b.AddFloats(delta, TINYGLTF_TYPE_VEC3)}});
  }
  std::vector<float> times;
  std::vector<float> weights;
  for (int p = 0; p < mesh.num_frames(); ++p) {
    times.push_back(static_cast<float>(p) / fps);
    for (int k = 1; k < mesh.num_frames(); ++k) weights.push_back(k == p ? 1.0f : 0.0f);
  }
  b.AddChannel(0, name, node, "weights", times, weights, "STEP");
  return b;
}

// `mesh` with every coordinate rounded to a multiple of 2^-12, for MorphTargetFile(), and -0 made
// +0 (the morph sum gives +0, and Draco frames, hence content hashes, tell the two apart).
inline DeformingMesh RoundedTo4096ths(const DeformingMesh& mesh) {
  std::vector<float> positions = mesh.positions();
  for (float& x : positions) x = std::round(x * 4096.0f) / 4096.0f + 0.0f;
  absl::StatusOr<DeformingMesh> out = DeformingMesh::Create(mesh.triangles(), mesh.num_vertices(),
                                                            std::move(positions), mesh.source());
  return *std::move(out);
}

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_CORE_IO_GLTF_BUILDER_H_
