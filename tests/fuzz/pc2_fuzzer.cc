// Fuzzes ParsePc2() over a fixed 4-vertex OBJ: any bytes either give INVALID_ARGUMENT or a mesh
// whose frames are exactly the payload after the 32-byte header.
#include <cstdint>
#include <cstring>

#include "core/io/obj.h"
#include "core/io/pc2.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  static const gallop::MeshFrame* const obj = [] {
    absl::StatusOr<gallop::MeshFrame> parsed = gallop::ParseObj(kPc2FuzzObj, "fixed.obj");
    GALLOP_FUZZ_CHECK(parsed.ok());
    return new gallop::MeshFrame(*std::move(parsed));
  }();
  absl::StatusOr<gallop::DeformingMesh> mesh =
      gallop::ParsePc2(AsText(data, size), "fuzz.pc2", *obj, "fixed.obj");
  if (!mesh.ok()) {
    GALLOP_FUZZ_CHECK(mesh.status().code() == absl::StatusCode::kInvalidArgument);
    return 0;
  }
  constexpr size_t kHeaderBytes = 32;
  GALLOP_FUZZ_CHECK(mesh->num_vertices() == obj->num_vertices());
  GALLOP_FUZZ_CHECK(mesh->triangles() == obj->triangles);
  GALLOP_FUZZ_CHECK(mesh->positions().size() * sizeof(float) == size - kHeaderBytes);
  GALLOP_FUZZ_CHECK(
      std::memcmp(mesh->positions().data(), data + kHeaderBytes, size - kHeaderBytes) == 0);
  return 0;
}
