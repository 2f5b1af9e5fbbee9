// FBX files for the FBX reader's tests and fuzz seeds, made from glTF models (gltf_builder.h)
// by assimp: its glTF importer, then its ASCII FBX exporter. Binary FBX is not written: assimp
// 5.2.5's binary FBX exporter pads records wrongly and its own importer refuses the result
// ("FBX-Tokenize ... block offset is out of range"; assimp issue #4686).
#ifndef GALLOP_TESTS_CORE_IO_FBX_WRITER_H_
#define GALLOP_TESTS_CORE_IO_FBX_WRITER_H_

#include <assimp/cexport.h>
#include <assimp/scene.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "tests/core/io/gltf_builder.h"

namespace gallop::testing {

// The model as assimp imports it (no post-processing), owned by the caller.
inline absl::StatusOr<std::unique_ptr<aiScene>> AssimpSceneOf(GltfBuilder& model) {
  const std::string glb = model.Bytes(true);
  Assimp::Importer importer;
  if (importer.ReadFileFromMemory(glb.data(), glb.size(), 0, "glb") == nullptr) {
    return absl::InternalError(absl::StrCat("assimp glTF import: ", importer.GetErrorString()));
  }
  return std::unique_ptr<aiScene>(importer.GetOrphanedScene());
}

// `scene` as ASCII FBX. assimp's FBX exporter writes key times as if they were seconds, so they
// are converted to seconds (ticks per second 1) first.
inline absl::StatusOr<std::string> FbxBytes(aiScene& scene) {
  for (unsigned a = 0; a < scene.mNumAnimations; ++a) {
    aiAnimation& animation = *scene.mAnimations[a];
    const double ticks = animation.mTicksPerSecond > 0 ? animation.mTicksPerSecond : 1;
    for (unsigned c = 0; c < animation.mNumChannels; ++c) {
      aiNodeAnim& ch = *animation.mChannels[c];
      for (unsigned k = 0; k < ch.mNumPositionKeys; ++k) ch.mPositionKeys[k].mTime /= ticks;
      for (unsigned k = 0; k < ch.mNumRotationKeys; ++k) ch.mRotationKeys[k].mTime /= ticks;
      for (unsigned k = 0; k < ch.mNumScalingKeys; ++k) ch.mScalingKeys[k].mTime /= ticks;
    }
    animation.mDuration /= ticks;
    animation.mTicksPerSecond = 1;
  }
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(&scene, "fbxa");
  if (blob == nullptr) {
    return absl::InternalError(absl::StrCat("assimp FBX export: ", exporter.GetErrorString()));
  }
  return std::string(static_cast<const char*>(blob->data), blob->size);
}

inline absl::StatusOr<std::string> FbxBytes(GltfBuilder& model) {
  absl::StatusOr<std::unique_ptr<aiScene>> scene = AssimpSceneOf(model);
  if (!scene.ok()) return scene.status();
  return FbxBytes(**scene);
}

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_CORE_IO_FBX_WRITER_H_
