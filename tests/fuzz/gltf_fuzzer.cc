// Fuzzes ParseGltf(): any bytes (a .glb or glTF JSON with embedded buffers) keep the contract of
// CheckClipResult(). The first byte picks the read options (ClipReadOptions()), so the sampled
// and keyframe-time paths and animation choice by name and index are all reached.
#include <cstdint>

#include "core/io/gltf.h"
#include "tests/fuzz/clip_fuzzing.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  if (size == 0) return 0;
  const gallop::DeformingMeshReadOptions options = ClipReadOptions(data[0]);
  CheckClipResult(gallop::ParseGltf(AsText(data + 1, size - 1), "fuzz.glb", options), options);
  return 0;
}
