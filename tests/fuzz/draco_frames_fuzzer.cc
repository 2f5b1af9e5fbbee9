// Fuzzes DecodeDracoFrames() on the input cut into frames at each "DRACO" magic: any bytes either
// give INVALID_ARGUMENT or a mesh with one frame per input frame (DeformingMesh::Create has then
// checked the triangles and the finite positions).
#include <cstdint>
#include <string>
#include <vector>

#include "core/io/draco_frames.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  const std::vector<std::string> frames = SplitDracoFrames(AsText(data, size));
  absl::StatusOr<gallop::DeformingMesh> mesh = gallop::DecodeDracoFrames(frames, "fuzz");
  if (!mesh.ok()) {
    GALLOP_FUZZ_CHECK(mesh.status().code() == absl::StatusCode::kInvalidArgument);
    return 0;
  }
  GALLOP_FUZZ_CHECK(mesh->num_frames() == static_cast<int>(frames.size()));
  GALLOP_FUZZ_CHECK(mesh->positions().size() ==
                    static_cast<size_t>(mesh->num_frames()) * mesh->num_vertices() * 3);
  return 0;
}
