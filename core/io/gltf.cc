#include "core/io/gltf.h"

#include <exception>
#include <limits>
#include <optional>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/strip.h"
#include "core/io/file_util.h"
#include "core/io/gltf_animation.h"
#include "core/io/gltf_scene.h"
#include "core/io/tinygltf.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

// The folder external buffers resolve against; nullopt when reading from memory.
struct FileAccess {
  std::optional<std::filesystem::path> base_dir;
};

bool FileExists(const std::string& path, void* user) {
  const auto* access = static_cast<const FileAccess*>(user);
  std::error_code ec;
  return access->base_dir.has_value() && std::filesystem::is_regular_file(path, ec);
}

std::string ExpandFilePath(const std::string& path, void*) { return path; }

bool ReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                   void* user) {
  const auto* access = static_cast<const FileAccess*>(user);
  if (!access->base_dir.has_value()) {
    if (err != nullptr) *err += absl::StrCat("'", path, "': external files are not read here\n");
    return false;
  }
  absl::StatusOr<std::string> bytes = ReadFileToString(path);
  if (!bytes.ok()) {
    if (err != nullptr) *err += absl::StrCat(bytes.status().message(), "\n");
    return false;
  }
  out->assign(bytes->begin(), bytes->end());
  return true;
}

bool RefuseWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err != nullptr) *err += "writing is not supported\n";
  return false;
}

// Keeps no pixels: only geometry and animation are read.
bool SkipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
               const unsigned char*, int, void*) {
  return true;
}

absl::StatusOr<tinygltf::Model> ParseModel(absl::string_view bytes, const std::string& source,
                                           FileAccess access) {
  if (bytes.size() >= std::numeric_limits<unsigned int>::max()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": ", bytes.size(), " bytes, more than glTF's 4 GiB"));
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&SkipImage, nullptr);
  loader.SetFsCallbacks({&FileExists, &ExpandFilePath, &ReadWholeFile, &RefuseWrite, &access});
  tinygltf::Model model;
  std::string err;
  std::string warn;
  const std::string base_dir = access.base_dir.has_value() ? access.base_dir->string() : "";
  const bool binary = bytes.size() >= 4 && bytes.substr(0, 4) == "glTF";
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                              reinterpret_cast<const unsigned char*>(bytes.data()),
                                              static_cast<unsigned int>(bytes.size()), base_dir)
                : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                             static_cast<unsigned int>(bytes.size()), base_dir);
  } catch (const std::exception& e) {
    err = e.what();
    ok = false;
  }
  if (!ok) {
    std::string message(absl::StripTrailingAsciiWhitespace(err));
    if (message.empty()) message = "unreadable";
    return absl::InvalidArgumentError(absl::StrCat(
        source, ": not a glTF 2.0 ", binary ? "binary (.glb)" : "JSON", " file: ", message));
  }
  return model;
}

std::string ListAnimations(const tinygltf::Model& model) {
  std::vector<std::string> names;
  for (size_t a = 0; a < model.animations.size(); ++a) {
    names.push_back(absl::StrCat(a, " '", model.animations[a].name, "'"));
  }
  return absl::StrJoin(names, ", ");
}

absl::StatusOr<int> ChooseAnimation(const tinygltf::Model& model, const std::string& wanted,
                                    const std::string& source) {
  const int count = static_cast<int>(model.animations.size());
  if (count == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": holds no animation; one pose is not a deforming mesh"));
  }
  if (wanted.empty()) {
    if (count == 1) return 0;
    return absl::InvalidArgumentError(absl::StrCat(source, ": holds ", count, " animations (",
                                                   ListAnimations(model),
                                                   "); choose one by name or index"));
  }
  for (int a = 0; a < count; ++a) {
    if (model.animations[a].name == wanted) return a;
  }
  int index = -1;
  if (absl::SimpleAtoi(wanted, &index) && index >= 0 && index < count) return index;
  return absl::InvalidArgumentError(absl::StrCat(source, ": no animation named '", wanted,
                                                 "' or of that index (file has ",
                                                 ListAnimations(model), ")"));
}

}  // namespace

absl::StatusOr<DeformingMesh> DeformingMeshFromGltfModel(const tinygltf::Model& model,
                                                         std::string source,
                                                         const DeformingMeshReadOptions& options) {
  GALLOP_ASSIGN_OR_RETURN(const int animation, ChooseAnimation(model, options.animation, source));
  GALLOP_ASSIGN_OR_RETURN(GltfScene scene, GatherGltfScene(model, source, options.max_coordinates));
  GALLOP_ASSIGN_OR_RETURN(GltfFrames frames,
                          EvaluateGltfAnimation(model, scene, animation, options.sample_rate,
                                                options.max_coordinates, source));
  return DeformingMesh::Create(std::move(scene.triangles), scene.num_vertices,
                               std::move(frames.positions), std::move(source));
}

absl::StatusOr<DeformingMesh> ReadGltf(const std::filesystem::path& file,
                                       const DeformingMeshReadOptions& options) {
  GALLOP_ASSIGN_OR_RETURN(const std::string bytes, ReadFileToString(file));
  FileAccess access;
  access.base_dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  GALLOP_ASSIGN_OR_RETURN(const tinygltf::Model model, ParseModel(bytes, file.string(), access));
  return DeformingMeshFromGltfModel(model, file.string(), options);
}

absl::StatusOr<DeformingMesh> ParseGltf(absl::string_view bytes, std::string source,
                                        const DeformingMeshReadOptions& options) {
  GALLOP_ASSIGN_OR_RETURN(const tinygltf::Model model, ParseModel(bytes, source, FileAccess{}));
  return DeformingMeshFromGltfModel(model, std::move(source), options);
}

}  // namespace gallop
