// Fuzzes ParseGltf(): any bytes (a .glb or glTF JSON with embedded buffers) either give
// INVALID_ARGUMENT or RESOURCE_EXHAUSTED, or a mesh of at least 2 frames whose triangles index
// its vertices and whose coordinates are finite. The first byte picks the read options, so the
// sampled and keyframe-time paths and animation choice by name and index are all reached.
#include <cmath>
#include <cstdint>
#include <string>

#include "core/io/gltf.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  if (size == 0) return 0;
  gallop::DeformingMeshReadOptions options;
  // Small enough for libFuzzer's memory limit whatever the clip's length.
  options.max_coordinates = int64_t{1} << 22;
  const uint8_t mode = data[0];
  if (mode & 1) options.sample_rate = 1 + (mode >> 4);
  if (mode & 2) options.animation = (mode & 4) ? "1" : "walk";
  const absl::StatusOr<gallop::DeformingMesh> mesh =
      gallop::ParseGltf(AsText(data + 1, size - 1), "fuzz.glb", options);
  if (!mesh.ok()) {
    GALLOP_FUZZ_CHECK(mesh.status().code() == absl::StatusCode::kInvalidArgument ||
                      mesh.status().code() == absl::StatusCode::kResourceExhausted);
    return 0;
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
  return 0;
}
