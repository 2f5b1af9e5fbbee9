#include "core/io/fbx.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <exception>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "core/io/assimp_scene.h"
#include "core/io/file_util.h"
#include "core/io/gltf.h"
#include "core/io/tinygltf.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

constexpr absl::string_view kBinaryMagic = "Kaydara FBX Binary";
// How far into an ASCII file its header is looked for.
constexpr size_t kAsciiHeaderWindow = 4096;

bool LooksLikeFbx(absl::string_view bytes) {
  if (absl::StartsWith(bytes, kBinaryMagic)) return true;
  const absl::string_view head = bytes.substr(0, kAsciiHeaderWindow);
  return absl::StartsWith(head, "; FBX") || absl::StrContains(head, "FBXHeaderExtension");
}

}  // namespace

absl::StatusOr<DeformingMesh> ReadFbx(const std::filesystem::path& file,
                                      const DeformingMeshReadOptions& options) {
  GALLOP_ASSIGN_OR_RETURN(const std::string bytes, ReadFileToString(file));
  return ParseFbx(bytes, file.string(), options);
}

absl::StatusOr<DeformingMesh> ParseFbx(absl::string_view bytes, std::string source,
                                       const DeformingMeshReadOptions& options) {
  if (!LooksLikeFbx(bytes)) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": not an FBX file (no \"", kBinaryMagic,
                                                   "\" magic and no ASCII FBX header in the first ",
                                                   kAsciiHeaderWindow, " bytes)"));
  }
  Assimp::Importer importer;
  // Pivots as nodes of their own would rename the animated nodes ("$AssimpFbx$" helpers).
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_TEXTURES, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_CAMERAS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_LIGHTS, false);
  // assimp makes one vertex per polygon corner; without the attributes that differ between the
  // corners of one FBX vertex (normals, UVs, colours, tangents), JoinIdenticalVertices merges
  // them back into one vertex per position, numbered in order of first use.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                  aiComponent_COLORS | aiComponent_TEXCOORDS |
                                  aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS);
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(),
                                        aiProcess_RemoveComponent | aiProcess_JoinIdenticalVertices,
                                        "fbx");
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": not an FBX file assimp can import: ", e.what()));
  }
  if (scene == nullptr) {
    std::string message(absl::StripTrailingAsciiWhitespace(importer.GetErrorString()));
    if (message.empty()) message = "unreadable";
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": not an FBX file assimp can import: ", message));
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": assimp imported the file incompletely"));
  }
  GALLOP_ASSIGN_OR_RETURN(const tinygltf::Model model,
                          AssimpSceneToGltfModel(*scene, source, options.max_coordinates));
  return DeformingMeshFromGltfModel(model, std::move(source), options);
}

}  // namespace gallop
