#include "core/io/gltf_draco.h"

#include <limits>
#include <memory>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/draco_header.h"
#include "draco/attributes/point_attribute.h"
#include "draco/compression/decode.h"
#include "draco/core/decoder_buffer.h"
#include "draco/mesh/mesh.h"

namespace gallop {
namespace {

// Integer and floating-point types only: Draco converts a DT_BOOL value by reading a C++ bool,
// undefined for bytes other than 0 and 1 (as draco_frames.cc refuses them too).
bool IsNumber(draco::DataType type) { return type >= draco::DT_INT8 && type <= draco::DT_FLOAT64; }

}  // namespace

absl::StatusOr<DracoPrimitive> DecodeDracoPrimitive(absl::string_view bytes,
                                                    const std::map<std::string, int>& attributes,
                                                    const std::map<std::string, int>& components,
                                                    absl::string_view where) {
  auto error = [&](absl::string_view what) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ".extensions.KHR_draco_mesh_compression: ", what));
  };
  if (const absl::Status declared =
          CheckDracoDeclaredCounts(std::string_view(bytes.data(), bytes.size()));
      !declared.ok()) {
    return error(declared.message());
  }
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok() || decoded.value() == nullptr) {
    return error(absl::StrCat("not a Draco mesh (",
                              decoded.ok() ? "" : decoded.status().error_msg_string(), ")"));
  }
  const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  if (mesh->num_points() > static_cast<uint32_t>(std::numeric_limits<int32_t>::max() / 16)) {
    return error(absl::StrCat(mesh->num_points(), " points, too many"));
  }
  DracoPrimitive out;
  out.num_points = static_cast<int>(mesh->num_points());
  out.indices.reserve(static_cast<size_t>(mesh->num_faces()) * 3);
  for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t point = mesh->face(f)[k].value();
      if (point >= mesh->num_points()) {
        return error(
            absl::StrCat("face ", f.value(), " names point ", point, " of ", mesh->num_points()));
      }
      out.indices.push_back(point);
    }
  }
  for (const auto& [name, id] : attributes) {
    const auto want = components.find(name);
    if (want == components.end()) continue;
    const draco::PointAttribute* attribute =
        id < 0 ? nullptr : mesh->GetAttributeByUniqueId(static_cast<uint32_t>(id));
    if (attribute == nullptr)
      return error(absl::StrCat("attributes.", name, " ", id, ": no such Draco attribute"));
    if (attribute->num_components() != want->second || !IsNumber(attribute->data_type())) {
      return error(absl::StrCat("attributes.", name, " ", id, ": ",
                                static_cast<int>(attribute->num_components()),
                                " components of Draco type ", attribute->data_type(), ", expected ",
                                want->second, " numeric ones"));
    }
    std::vector<float>& values = out.attributes[name];
    values.resize(static_cast<size_t>(out.num_points) * want->second);
    for (draco::PointIndex p(0); p < mesh->num_points(); ++p) {
      if (!attribute->ConvertValue<float>(
              attribute->mapped_index(p), want->second,
              values.data() + static_cast<size_t>(p.value()) * want->second)) {
        return error(absl::StrCat("attributes.", name, ": point ", p.value(), " unreadable"));
      }
    }
  }
  return out;
}

}  // namespace gallop
