// KHR_draco_mesh_compression primitives of glTF: one Draco mesh bitstream per primitive, whose
// attributes the extension maps to glTF attribute names by Draco unique id.
#ifndef GALLOP_CORE_IO_GLTF_DRACO_H_
#define GALLOP_CORE_IO_GLTF_DRACO_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace gallop {

struct DracoPrimitive {
  int num_points = 0;
  // Three point indices per face, in Draco's decoded order.
  std::vector<uint32_t> indices;
  // Per requested glTF attribute name: num_points * components values, converted to float.
  std::map<std::string, std::vector<float>> attributes;
};

// Decodes `bytes` (the extension's bufferView) and reads, for each (glTF name -> Draco unique id)
// in `attributes`, that attribute with `components[name]` components per point (POSITION 3,
// JOINTS_n and WEIGHTS_n 4). `where` names the primitive in messages.
// Errors (INVALID_ARGUMENT): a header whose counts the bytes cannot back (checked before Draco
// sizes anything by them), bytes Draco cannot decode or that hold a point cloud, a unique id with
// no attribute, an attribute with another component count or a non-numeric type.
absl::StatusOr<DracoPrimitive> DecodeDracoPrimitive(absl::string_view bytes,
                                                    const std::map<std::string, int>& attributes,
                                                    const std::map<std::string, int>& components,
                                                    absl::string_view where);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_GLTF_DRACO_H_
