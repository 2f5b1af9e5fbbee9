// Checked reads of glTF accessors from a parsed tinygltf::Model: every index, count, offset and
// stride the file gives is checked against what it points into before anything is sized or read
// by it, so a malformed file is an error naming the accessor and the field that uses it.
#ifndef GALLOP_CORE_IO_GLTF_ACCESSOR_H_
#define GALLOP_CORE_IO_GLTF_ACCESSOR_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace tinygltf {
class Model;
}

namespace gallop {

// Where messages point: "<file>: <field> -> accessors[i]: ...", with field e.g.
// "meshes[0].primitives[1].attributes.POSITION".
struct AccessorUse {
  absl::string_view source;
  absl::string_view field;
};

// The elements of accessor `index` as floats, `components` per element (1 SCALAR, 3 VEC3, 4 VEC4,
// 16 MAT4, column-major as stored), count * components values. FLOAT components are read as they
// are; with `allow_normalized`, normalized UNSIGNED_BYTE/UNSIGNED_SHORT/BYTE/SHORT components are
// mapped to [0, 1] / [-1, 1] as the glTF specification defines.
// Errors (INVALID_ARGUMENT): an index outside model.accessors, another type or component type, a
// sparse accessor or one without bufferView, a buffer view or buffer index out of range, a stride
// below the element size, elements reaching past the buffer view or the view past its buffer,
// and non-finite values.
absl::StatusOr<std::vector<float>> ReadFloatAccessor(const tinygltf::Model& model, int index,
                                                     int components, bool allow_normalized,
                                                     const AccessorUse& use);

// The elements of accessor `index` as unsigned integers (UNSIGNED_BYTE, UNSIGNED_SHORT or
// UNSIGNED_INT components, not normalized), `components` per element: indices (1) and joints (4).
// Errors as ReadFloatAccessor().
absl::StatusOr<std::vector<uint32_t>> ReadUintAccessor(const tinygltf::Model& model, int index,
                                                       int components, const AccessorUse& use);

// The bytes of buffer view `index`, checked against its buffer. Errors as ReadFloatAccessor().
absl::StatusOr<absl::string_view> BufferViewBytes(const tinygltf::Model& model, int index,
                                                  const AccessorUse& use);

// The element count of accessor `index` (checked to exist), for count comparisons.
absl::StatusOr<int64_t> AccessorCount(const tinygltf::Model& model, int index,
                                      const AccessorUse& use);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_GLTF_ACCESSOR_H_
