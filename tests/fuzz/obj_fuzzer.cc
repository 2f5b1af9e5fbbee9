// Fuzzes ParseObj(): any bytes either give INVALID_ARGUMENT or a mesh whose triangles are in range
// and distinct-cornered, and that mesh survives FormatObj() -> ParseObj() unchanged.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/io/obj.h"
#include "tests/fuzz/fuzz_input.h"

namespace gallop::fuzz {
namespace {

bool SameFloat(float a, float b) {
  return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof(float)) == 0;
}

void CheckMesh(const MeshFrame& mesh) {
  GALLOP_FUZZ_CHECK(mesh.positions.size() % 3 == 0);
  GALLOP_FUZZ_CHECK(mesh.triangle_lines.size() == static_cast<size_t>(mesh.triangles.rows()));
  for (Eigen::Index t = 0; t < mesh.triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      GALLOP_FUZZ_CHECK(mesh.triangles(t, k) >= 0 && mesh.triangles(t, k) < mesh.num_vertices());
    }
    GALLOP_FUZZ_CHECK(mesh.triangles(t, 0) != mesh.triangles(t, 1) &&
                      mesh.triangles(t, 1) != mesh.triangles(t, 2) &&
                      mesh.triangles(t, 0) != mesh.triangles(t, 2));
  }
}

void CheckRoundTrip(const MeshFrame& mesh) {
  const std::string text = FormatObj(mesh.positions, mesh.triangles);
  absl::StatusOr<MeshFrame> again = ParseObj(text, "formatted.obj");
  GALLOP_FUZZ_CHECK(again.ok());
  GALLOP_FUZZ_CHECK(again->triangles == mesh.triangles);
  GALLOP_FUZZ_CHECK(again->positions.size() == mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    GALLOP_FUZZ_CHECK(SameFloat(again->positions[i], mesh.positions[i]));
  }
}

}  // namespace
}  // namespace gallop::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  absl::StatusOr<gallop::MeshFrame> mesh = gallop::ParseObj(AsText(data, size), "fuzz.obj");
  if (!mesh.ok()) {
    GALLOP_FUZZ_CHECK(mesh.status().code() == absl::StatusCode::kInvalidArgument);
    return 0;
  }
  CheckMesh(*mesh);
  CheckRoundTrip(*mesh);
  return 0;
}
