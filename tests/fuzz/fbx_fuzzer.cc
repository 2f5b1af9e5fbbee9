// Fuzzes ParseFbx(): any bytes (binary or ASCII FBX, imported by assimp) keep the contract of
// CheckClipResult(). The first byte picks the read options (ClipReadOptions()), so the sampled
// and keyframe-time paths and animation choice by name and index are all reached.
#include <cstdint>

#include "core/io/fbx.h"
#include "tests/fuzz/clip_fuzzing.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  if (size == 0) return 0;
  const gallop::DeformingMeshReadOptions options = ClipReadOptions(data[0]);
  CheckClipResult(gallop::ParseFbx(AsText(data + 1, size - 1), "fuzz.fbx", options), options);
  return 0;
}
