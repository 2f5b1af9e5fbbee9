// POINTCACHE2 reading and writing: a 32-byte little-endian header, then samples x points x 3
// float32. Reading validates every header field against the OBJ and the file size before copying
// the payload once; O(file size).
#include "core/io/pc2.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/io/file_util.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

static_assert(std::endian::native == std::endian::little,
              "PC2 is little-endian; this reader copies the payload without swapping");

constexpr char kMagic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr size_t kHeaderBytes = 32;

struct Pc2Header {
  char magic[12];
  int32_t version;
  int32_t points;
  float start_frame;
  float sample_rate;
  int32_t samples;
};
static_assert(sizeof(Pc2Header) == kHeaderBytes);

}  // namespace

absl::StatusOr<DeformingMesh> ReadObjPc2(const std::filesystem::path& obj_or_pc2) {
  GALLOP_ASSIGN_OR_RETURN(const ObjCachePaths paths, ObjAndCachePaths(obj_or_pc2, ".pc2"));
  GALLOP_ASSIGN_OR_RETURN(MeshFrame obj, ReadObjFile(paths.obj));
  GALLOP_ASSIGN_OR_RETURN(const std::string data, ReadFileToString(paths.cache));
  return ParsePc2(data, paths.cache.string(), std::move(obj), paths.obj.string());
}

absl::StatusOr<DeformingMesh> ParsePc2(absl::string_view pc2, std::string pc2_name, MeshFrame obj,
                                       absl::string_view obj_name) {
  const std::string& where = pc2_name;
  if (pc2.size() < kHeaderBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": ", pc2.size(), " bytes, shorter than the 32-byte header"));
  }
  Pc2Header header;
  std::memcpy(&header, pc2.data(), kHeaderBytes);
  if (std::memcmp(header.magic, kMagic, sizeof(kMagic)) != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": field magic is not \"POINTCACHE2\\0\""));
  }
  if (header.version != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": field version is ", header.version, ", expected 1"));
  }
  if (header.points != obj.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": field points is ", header.points,
                                                   ", but ", obj_name, " has ", obj.num_vertices(),
                                                   " vertices"));
  }
  if (header.samples < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": field samples is ", header.samples, ", expected at least 1"));
  }
  // Both factors are non-negative int32, so the products fit in 64 bits; the size check comes
  // before the allocation, which therefore never exceeds the input.
  const uint64_t floats =
      static_cast<uint64_t>(header.samples) * static_cast<uint64_t>(header.points) * 3;
  const uint64_t expected_bytes = kHeaderBytes + floats * sizeof(float);
  if (pc2.size() != expected_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": ", pc2.size(), " bytes, but field samples = ", header.samples,
                     " and points = ", header.points, " need ", expected_bytes,
                     pc2.size() < expected_bytes ? " (truncated)" : " (trailing data)"));
  }
  std::vector<float> positions(static_cast<size_t>(floats));
  // An OBJ without vertices leaves positions empty, and memcpy must not see its null data().
  if (!positions.empty()) {
    std::memcpy(positions.data(), pc2.data() + kHeaderBytes, positions.size() * sizeof(float));
  }
  const int num_vertices = obj.num_vertices();
  return DeformingMesh::Create(std::move(obj.triangles), num_vertices, std::move(positions),
                               std::move(pc2_name));
}

absl::Status WriteObjPc2(const DeformingMesh& mesh, const std::filesystem::path& obj_or_pc2) {
  GALLOP_ASSIGN_OR_RETURN(const ObjCachePaths paths, ObjAndCachePaths(obj_or_pc2, ".pc2"));
  const size_t frame_floats = static_cast<size_t>(mesh.num_vertices()) * 3;
  GALLOP_RETURN_IF_ERROR(WriteStringToFile(
      paths.obj,
      FormatObj(absl::MakeConstSpan(mesh.positions().data(), frame_floats), mesh.triangles())));
  Pc2Header header;
  std::memcpy(header.magic, kMagic, sizeof(kMagic));
  header.version = 1;
  header.points = mesh.num_vertices();
  header.start_frame = 0.0f;
  header.sample_rate = 1.0f;
  header.samples = mesh.num_frames();
  std::string data(kHeaderBytes + mesh.positions().size() * sizeof(float), '\0');
  std::memcpy(data.data(), &header, kHeaderBytes);
  std::memcpy(data.data() + kHeaderBytes, mesh.positions().data(),
              mesh.positions().size() * sizeof(float));
  return WriteStringToFile(paths.cache, data);
}

}  // namespace gallop
