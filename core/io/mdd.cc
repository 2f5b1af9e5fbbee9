// MDD point-cache reading and writing. Reading validates the header against the OBJ and the file
// size before it allocates, then converts the big-endian payload once; O(file size).
#include "core/io/mdd.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/coding.h"
#include "core/io/file_util.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

constexpr size_t kHeaderBytes = 8;

int32_t Int32At(absl::string_view bytes, size_t at) {
  return static_cast<int32_t>(static_cast<uint32_t>(DecodeBigEndian(bytes.data() + at, 4)));
}

float FloatAt(absl::string_view bytes, size_t at) {
  return std::bit_cast<float>(static_cast<uint32_t>(DecodeBigEndian(bytes.data() + at, 4)));
}

void PutFloat(std::string* dst, float value) {
  PutBigEndian(dst, std::bit_cast<uint32_t>(value), 4);
}

}  // namespace

absl::StatusOr<DeformingMesh> ReadObjMdd(const std::filesystem::path& obj_or_mdd) {
  GALLOP_ASSIGN_OR_RETURN(const ObjCachePaths paths, ObjAndCachePaths(obj_or_mdd, ".mdd"));
  GALLOP_ASSIGN_OR_RETURN(MeshFrame obj, ReadObjFile(paths.obj));
  GALLOP_ASSIGN_OR_RETURN(const std::string data, ReadFileToString(paths.cache));
  return ParseMdd(data, paths.cache.string(), std::move(obj), paths.obj.string());
}

absl::StatusOr<DeformingMesh> ParseMdd(absl::string_view mdd, std::string mdd_name, MeshFrame obj,
                                       absl::string_view obj_name) {
  const std::string& where = mdd_name;
  if (mdd.size() < kHeaderBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": ", mdd.size(), " bytes, shorter than the 8-byte header"));
  }
  const int32_t frames = Int32At(mdd, 0);
  const int32_t points = Int32At(mdd, 4);
  if (frames < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": field frames is ", frames, ", expected at least 1"));
  }
  if (points != obj.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": field points is ", points, ", but ",
                                                   obj_name, " has ", obj.num_vertices(),
                                                   " vertices"));
  }
  // Both factors are non-negative int32, so the products fit in 64 bits; the size check comes
  // before the allocation, which therefore never exceeds the input.
  const uint64_t floats = static_cast<uint64_t>(frames) * static_cast<uint64_t>(points) * 3;
  const uint64_t times_bytes = static_cast<uint64_t>(frames) * 4;
  const uint64_t expected_bytes = kHeaderBytes + times_bytes + floats * 4;
  if (mdd.size() != expected_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": ", mdd.size(), " bytes, but field frames = ", frames,
                     " and points = ", points, " need ", expected_bytes,
                     mdd.size() < expected_bytes ? " (truncated)" : " (trailing data)"));
  }
  for (int32_t p = 0; p < frames; ++p) {
    const float time = FloatAt(mdd, kHeaderBytes + 4 * static_cast<size_t>(p));
    if (!std::isfinite(time)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": field time of frame ", p, " is not finite"));
    }
  }
  std::vector<float> positions(static_cast<size_t>(floats));
  const size_t payload = kHeaderBytes + static_cast<size_t>(times_bytes);
  for (size_t i = 0; i < positions.size(); ++i) positions[i] = FloatAt(mdd, payload + 4 * i);
  const int num_vertices = obj.num_vertices();
  return DeformingMesh::Create(std::move(obj.triangles), num_vertices, std::move(positions),
                               std::move(mdd_name));
}

absl::Status WriteObjMdd(const DeformingMesh& mesh, const std::filesystem::path& obj_or_mdd,
                         double frame_rate) {
  GALLOP_ASSIGN_OR_RETURN(const ObjCachePaths paths, ObjAndCachePaths(obj_or_mdd, ".mdd"));
  if (!(frame_rate > 0) || !std::isfinite(frame_rate)) {
    return absl::InvalidArgumentError(
        absl::StrCat(paths.cache.string(), ": frame rate ", frame_rate, " is not positive"));
  }
  const size_t frame_floats = static_cast<size_t>(mesh.num_vertices()) * 3;
  GALLOP_RETURN_IF_ERROR(WriteStringToFile(
      paths.obj,
      FormatObj(absl::MakeConstSpan(mesh.positions().data(), frame_floats), mesh.triangles())));
  std::string data;
  data.reserve(kHeaderBytes + 4 * mesh.num_frames() + 4 * mesh.positions().size());
  PutBigEndian(&data, static_cast<uint32_t>(mesh.num_frames()), 4);
  PutBigEndian(&data, static_cast<uint32_t>(mesh.num_vertices()), 4);
  for (int p = 0; p < mesh.num_frames(); ++p) PutFloat(&data, static_cast<float>(p / frame_rate));
  for (const float v : mesh.positions()) PutFloat(&data, v);
  return WriteStringToFile(paths.cache, data);
}

}  // namespace gallop
