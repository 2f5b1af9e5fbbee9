// What the fuzz targets of the readers of animation clips (glTF, FBX) share: the read options
// picked by the input's first byte, and the contract every result must keep.
#ifndef GALLOP_TESTS_FUZZ_CLIP_FUZZING_H_
#define GALLOP_TESTS_FUZZ_CLIP_FUZZING_H_

#include <cmath>
#include <cstdint>

#include "absl/status/statusor.h"
#include "core/io/read_options.h"
#include "core/types.h"
#include "tests/fuzz/fuzz_input.h"

namespace gallop::fuzz {

// Bit 0: sample at 1 + (mode >> 4) frames per second, else at keyframe times; bit 1: choose an
// animation, by index "1" (bit 2) or by name "walk".
inline DeformingMeshReadOptions ClipReadOptions(uint8_t mode) {
  DeformingMeshReadOptions options;
  // Small enough for libFuzzer's memory limit whatever the clip's length.
  options.max_coordinates = int64_t{1} << 22;
  if (mode & 1) options.sample_rate = 1 + (mode >> 4);
  if (mode & 2) options.animation = (mode & 4) ? "1" : "walk";
  return options;
}

// INVALID_ARGUMENT or RESOURCE_EXHAUSTED, or a mesh of at least 2 frames within the limit whose
// triangles index its vertices and whose coordinates are finite.
inline void CheckClipResult(const absl::StatusOr<DeformingMesh>& mesh,
                            const DeformingMeshReadOptions& options) {
  if (!mesh.ok()) {
    GALLOP_FUZZ_CHECK(mesh.status().code() == absl::StatusCode::kInvalidArgument ||
                      mesh.status().code() == absl::StatusCode::kResourceExhausted);
    return;
  }
  GALLOP_FUZZ_CHECK(mesh->num_frames() >= 2);
  GALLOP_FUZZ_CHECK(static_cast<int64_t>(mesh->positions().size()) <= options.max_coordinates);
  for (Eigen::Index t = 0; t < mesh->triangles().rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      GALLOP_FUZZ_CHECK(mesh->triangles()(t, k) >= 0 &&
                        mesh->triangles()(t, k) < mesh->num_vertices());
    }
  }
  for (float x : mesh->positions()) GALLOP_FUZZ_CHECK(std::isfinite(x));
}

}  // namespace gallop::fuzz

#endif  // GALLOP_TESTS_FUZZ_CLIP_FUZZING_H_
