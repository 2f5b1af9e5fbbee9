// Appends data to a glTF model in memory: bytes to its buffer 0 (created when missing, each
// view 4-byte aligned) as buffer views, and accessors over them. For models built rather than
// parsed: the FBX reader's (assimp_scene.h) and the tests'.
#ifndef GALLOP_CORE_IO_GLTF_BUFFER_H_
#define GALLOP_CORE_IO_GLTF_BUFFER_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/io/tinygltf.h"

namespace gallop {

class GltfBufferWriter {
 public:
  explicit GltfBufferWriter(tinygltf::Model& model) : model_(model) {
    if (model_.buffers.empty()) model_.buffers.emplace_back();
  }

  // An accessor of `values`, tinygltf `type` (TINYGLTF_TYPE_SCALAR, _VEC3, _MAT4 ...) floats per
  // element; returns its index.
  int AddFloats(const std::vector<float>& values, int type) {
    const int components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(type));
    return AddAccessor(values.data(), values.size() * sizeof(float), values.size() / components,
                       type, TINYGLTF_COMPONENT_TYPE_FLOAT);
  }
  // A SCALAR accessor of unsigned ints (indices).
  int AddUint32(const std::vector<uint32_t>& values) {
    return AddAccessor(values.data(), values.size() * 4, values.size(), TINYGLTF_TYPE_SCALAR,
                       TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  }
  // A JOINTS_n accessor: four unsigned shorts per vertex.
  int AddJoints(const std::vector<uint16_t>& values) {
    return AddAccessor(values.data(), values.size() * 2, values.size() / 4, TINYGLTF_TYPE_VEC4,
                       TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  }
  // A buffer view of `bytes` raw bytes; returns its index.
  int AddView(const void* data, size_t bytes) {
    std::vector<unsigned char>& buffer = model_.buffers[0].data;
    while (buffer.size() % 4 != 0) buffer.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buffer.size();
    view.byteLength = bytes;
    const auto* p = static_cast<const unsigned char*>(data);
    buffer.insert(buffer.end(), p, p + bytes);
    model_.bufferViews.push_back(view);
    return static_cast<int>(model_.bufferViews.size() - 1);
  }

 private:
  int AddAccessor(const void* data, size_t bytes, size_t count, int type, int component_type) {
    tinygltf::Accessor accessor;
    accessor.bufferView = AddView(data, bytes);
    accessor.count = count;
    accessor.type = type;
    accessor.componentType = component_type;
    model_.accessors.push_back(accessor);
    return static_cast<int>(model_.accessors.size() - 1);
  }

  tinygltf::Model& model_;
};

}  // namespace gallop

#endif  // GALLOP_CORE_IO_GLTF_BUFFER_H_
