// Fuzzes ParsePly(): any bytes either give INVALID_ARGUMENT or a mesh whose triangles refer to
// three distinct vertices of its own.
#include <cstdint>

#include "core/io/ply.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  absl::StatusOr<gallop::MeshFrame> mesh = gallop::ParsePly(AsText(data, size), "fuzz.ply");
  if (!mesh.ok()) {
    GALLOP_FUZZ_CHECK(mesh.status().code() == absl::StatusCode::kInvalidArgument);
    return 0;
  }
  GALLOP_FUZZ_CHECK(mesh->positions.size() % 3 == 0);
  for (Eigen::Index t = 0; t < mesh->triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      GALLOP_FUZZ_CHECK(mesh->triangles(t, k) >= 0 && mesh->triangles(t, k) < mesh->num_vertices());
      GALLOP_FUZZ_CHECK(mesh->triangles(t, k) != mesh->triangles(t, (k + 1) % 3));
    }
  }
  return 0;
}
