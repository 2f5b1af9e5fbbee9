// Accessor layout (glTF 2.0 specification, "Accessors" and "Buffers and Buffer Views"): element e
// of an accessor starts at buffer byte view.byteOffset + accessor.byteOffset + e * stride, with
// stride = view.byteStride or the element size when that is 0. All arithmetic is in uint64 after
// bounding every operand by the buffer's size, so nothing overflows.
#include "core/io/gltf_accessor.h"

#include <cmath>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/tinygltf.h"

namespace gallop {
namespace {

absl::Status Error(const AccessorUse& use, int index, absl::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat(use.source, ": ", use.field, " -> accessors[", index, "]: ", what));
}

const char* ComponentName(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
      return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT:
      return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return "FLOAT";
    default:
      return "unknown";
  }
}

int ComponentSize(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

int ComponentsOfType(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    case TINYGLTF_TYPE_MAT2:
      return 4;
    case TINYGLTF_TYPE_MAT3:
      return 9;
    case TINYGLTF_TYPE_MAT4:
      return 16;
    default:
      return 0;
  }
}

std::string TypeName(int components) {
  switch (components) {
    case 1:
      return "SCALAR";
    case 16:
      return "MAT4";
    default:
      return absl::StrCat("VEC", components);
  }
}

// The checked layout of one accessor: where element 0 starts, the stride and the count.
struct Layout {
  const unsigned char* first = nullptr;
  uint64_t stride = 0;
  uint64_t count = 0;
  int component_type = 0;
  bool normalized = false;
};

absl::StatusOr<absl::string_view> ViewBytes(const tinygltf::Model& model, int view_index,
                                            const AccessorUse& use, absl::string_view who) {
  auto error = [&](absl::string_view what) {
    return absl::InvalidArgumentError(absl::StrCat(use.source, ": ", use.field, who,
                                                   " -> bufferViews[", view_index, "]: ", what));
  };
  if (view_index < 0 || static_cast<size_t>(view_index) >= model.bufferViews.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat(use.source, ": ", use.field, who, ": bufferView ", view_index,
                     " out of range (file has ", model.bufferViews.size(), ")"));
  }
  const tinygltf::BufferView& view = model.bufferViews[view_index];
  if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model.buffers.size()) {
    return error(absl::StrCat("buffer ", view.buffer, " out of range (file has ",
                              model.buffers.size(), ")"));
  }
  const uint64_t size = model.buffers[view.buffer].data.size();
  if (view.byteOffset > size || view.byteLength > size - view.byteOffset) {
    return error(absl::StrCat("byteOffset ", view.byteOffset, " + byteLength ", view.byteLength,
                              " exceeds buffers[", view.buffer, "] of ", size, " bytes"));
  }
  return absl::string_view(
      reinterpret_cast<const char*>(model.buffers[view.buffer].data.data()) + view.byteOffset,
      view.byteLength);
}

absl::StatusOr<Layout> LayoutOf(const tinygltf::Model& model, int index, int components,
                                const AccessorUse& use) {
  if (index < 0 || static_cast<size_t>(index) >= model.accessors.size()) {
    return absl::InvalidArgumentError(absl::StrCat(use.source, ": ", use.field, ": accessor ",
                                                   index, " out of range (file has ",
                                                   model.accessors.size(), ")"));
  }
  const tinygltf::Accessor& accessor = model.accessors[index];
  if (ComponentsOfType(accessor.type) != components) {
    return Error(use, index,
                 absl::StrCat("type has ", ComponentsOfType(accessor.type),
                              " components, expected ", TypeName(components)));
  }
  const int component_size = ComponentSize(accessor.componentType);
  if (component_size == 0) {
    return Error(use, index, absl::StrCat("componentType ", accessor.componentType, " unknown"));
  }
  if (accessor.sparse.isSparse) return Error(use, index, "sparse accessors are not supported");
  if (accessor.bufferView < 0) return Error(use, index, "has no bufferView");
  absl::StatusOr<absl::string_view> view =
      ViewBytes(model, accessor.bufferView, use, absl::StrCat(" -> accessors[", index, "]"));
  if (!view.ok()) return view.status();
  const uint64_t element = static_cast<uint64_t>(component_size) * components;
  const uint64_t view_stride = model.bufferViews[accessor.bufferView].byteStride;
  if (view_stride != 0 && view_stride < element) {
    return Error(use, index,
                 absl::StrCat("bufferViews[", accessor.bufferView, "].byteStride ", view_stride,
                              " is below the element size ", element));
  }
  Layout layout;
  layout.stride = view_stride == 0 ? element : view_stride;
  layout.count = accessor.count;
  layout.component_type = accessor.componentType;
  layout.normalized = accessor.normalized;
  const uint64_t length = view->size();
  if (layout.count > 0) {
    // count <= length keeps (count - 1) * stride below 2^64 (stride <= 2^32 after the check).
    if (layout.stride > (uint64_t{1} << 32) || layout.count > length ||
        accessor.byteOffset > length ||
        (layout.count - 1) * layout.stride + element > length - accessor.byteOffset) {
      return Error(use, index,
                   absl::StrCat("count ", accessor.count, " at byteOffset ", accessor.byteOffset,
                                " with stride ", layout.stride, " exceeds bufferViews[",
                                accessor.bufferView, "] of ", length, " bytes"));
    }
  }
  layout.first = reinterpret_cast<const unsigned char*>(view->data()) + accessor.byteOffset;
  return layout;
}

template <typename T>
T Load(const unsigned char* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

}  // namespace

absl::StatusOr<std::vector<float>> ReadFloatAccessor(const tinygltf::Model& model, int index,
                                                     int components, bool allow_normalized,
                                                     const AccessorUse& use) {
  absl::StatusOr<Layout> layout = LayoutOf(model, index, components, use);
  if (!layout.ok()) return layout.status();
  const int type = layout->component_type;
  if (type != TINYGLTF_COMPONENT_TYPE_FLOAT &&
      !(allow_normalized && layout->normalized && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
    return Error(
        use, index,
        absl::StrCat("componentType ", ComponentName(type), layout->normalized ? " normalized" : "",
                     ", expected FLOAT", allow_normalized ? " or a normalized byte or short" : ""));
  }
  const int size = ComponentSize(type);
  std::vector<float> out(layout->count * components);
  for (uint64_t e = 0; e < layout->count; ++e) {
    const unsigned char* p = layout->first + e * layout->stride;
    for (int c = 0; c < components; ++c, p += size) {
      float v = 0;
      switch (type) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
          v = Load<float>(p);
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
          v = Load<uint8_t>(p) / 255.0f;
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
          v = Load<uint16_t>(p) / 65535.0f;
          break;
        case TINYGLTF_COMPONENT_TYPE_BYTE:
          v = std::max(Load<int8_t>(p) / 127.0f, -1.0f);
          break;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
          v = std::max(Load<int16_t>(p) / 32767.0f, -1.0f);
          break;
        default:
          break;
      }
      if (!std::isfinite(v)) {
        return Error(use, index, absl::StrCat("element ", e, " holds a non-finite value"));
      }
      out[e * components + c] = v;
    }
  }
  return out;
}

absl::StatusOr<std::vector<uint32_t>> ReadUintAccessor(const tinygltf::Model& model, int index,
                                                       int components, const AccessorUse& use) {
  absl::StatusOr<Layout> layout = LayoutOf(model, index, components, use);
  if (!layout.ok()) return layout.status();
  const int type = layout->component_type;
  if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
    return Error(use, index,
                 absl::StrCat("componentType ", ComponentName(type),
                              ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT"));
  }
  const int size = ComponentSize(type);
  std::vector<uint32_t> out(layout->count * components);
  for (uint64_t e = 0; e < layout->count; ++e) {
    const unsigned char* p = layout->first + e * layout->stride;
    for (int c = 0; c < components; ++c, p += size) {
      uint32_t v = 0;
      if (size == 1) v = Load<uint8_t>(p);
      if (size == 2) v = Load<uint16_t>(p);
      if (size == 4) v = Load<uint32_t>(p);
      out[e * components + c] = v;
    }
  }
  return out;
}

absl::StatusOr<absl::string_view> BufferViewBytes(const tinygltf::Model& model, int index,
                                                  const AccessorUse& use) {
  return ViewBytes(model, index, use, "");
}

absl::StatusOr<int64_t> AccessorCount(const tinygltf::Model& model, int index,
                                      const AccessorUse& use) {
  if (index < 0 || static_cast<size_t>(index) >= model.accessors.size()) {
    return absl::InvalidArgumentError(absl::StrCat(use.source, ": ", use.field, ": accessor ",
                                                   index, " out of range (file has ",
                                                   model.accessors.size(), ")"));
  }
  return static_cast<int64_t>(model.accessors[index].count);
}

}  // namespace gallop
