#include "client/remote/upload.h"

#include <CLI/CLI.hpp>
#include <filesystem>
#include <optional>
#include <system_error>

#include "absl/strings/match.h"
#include "client/input_flags.h"
#include "core/io/draco_frames.h"
#include "core/io/file_util.h"
#include "core/io/read_any.h"
#include "core/status_util.h"
#include "proto/analysis_option_fields.h"

namespace gallop::client {
namespace {

namespace fs = std::filesystem;

std::string DefaultName(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  std::error_code ec;
  if (fs::is_directory(p, ec)) return p.filename().string();
  return p.stem().string();
}

// A reader's status with `path` in front unless its message already names it.
absl::Status NamingPath(const absl::Status& status, const std::string& path) {
  if (absl::StrContains(status.message(), path)) return status;
  return Annotate(status, path);
}

bool IsDracoFolder(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return false;
  bool has_drc = false;
  for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    // A folder with other frame files too is ambiguous; ReadDeformingMesh() explains that.
    if (HasExtension(it->path(), ".obj") || HasExtension(it->path(), ".ply")) return false;
    has_drc = has_drc || HasExtension(it->path(), ".drc");
  }
  return has_drc;
}

absl::StatusOr<UploadSource> LoadDracoFolder(const std::string& path) {
  absl::StatusOr<std::vector<fs::path>> files = ListFramesByNumber(path, ".drc");
  if (!files.ok()) return files.status();
  UploadSource source;
  source.frames.reserve(files->size());
  for (const fs::path& file : *files) {
    absl::StatusOr<std::string> bytes = ReadFileToString(file);
    if (!bytes.ok()) return bytes.status();
    source.bytes += static_cast<int64_t>(bytes->size());
    source.frames.push_back(*std::move(bytes));
  }
  // The server decodes them anyway; decoding here too names the file at fault, which the
  // server cannot (it only sees frame numbers), and costs about a millisecond per frame.
  absl::StatusOr<DeformingMesh> mesh = ReadDracoFrames(*files);
  if (!mesh.ok()) return mesh.status();
  source.num_vertices = mesh->num_vertices();
  source.num_triangles = mesh->num_triangles();
  return source;
}

absl::StatusOr<UploadSource> LoadAndEncode(const std::string& path, const UploadFlags& flags) {
  absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(fs::path(path), flags.read);
  if (!mesh.ok()) return mesh.status();
  DracoEncodeOptions options;
  options.position_quantization_bits = flags.draco_bits;
  absl::StatusOr<std::vector<std::string>> frames = EncodeDracoFrames(*mesh, options);
  if (!frames.ok() && absl::IsInvalidArgument(frames.status())) {
    // Edgebreaker drops vertices no triangle uses; sequential keeps them, at about 3x the bytes.
    options.method = DracoMethod::kSequential;
    frames = EncodeDracoFrames(*mesh, options);
  }
  if (!frames.ok()) return frames.status();
  UploadSource source;
  source.frames = *std::move(frames);
  for (const std::string& f : source.frames) source.bytes += static_cast<int64_t>(f.size());
  source.num_vertices = mesh->num_vertices();
  source.num_triangles = mesh->num_triangles();
  source.encoded = true;
  return source;
}

}  // namespace

void AddUploadFlags(CLI::App* cmd, UploadFlags& flags) {
  cmd->add_option("--frame-rate", flags.frame_rate, "Playback rate of the input, frames per second")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  flags.analysis = AddAnalysisFlags(cmd, std::nullopt, [](const OptionSpec& spec) {
    return FindAnalysisOptionField(spec.key) != nullptr;
  });
  cmd->add_option("--draco-bits", flags.draco_bits,
                  "Position quantization of the frames the client encodes (0: lossless)")
      ->check(CLI::Range(0, 30))
      ->capture_default_str();
  AddInputFlags(cmd, flags.read);
  cmd->add_flag("-q,--quiet", flags.quiet, "No progress display on stderr");
}

v1::AnimationHeader MakeUploadHeader(const UploadFlags& flags) {
  v1::AnimationHeader header;
  header.set_frame_rate(flags.frame_rate);
  for (const auto& [spec, value] : flags.analysis.Given()) {
    // AddUploadFlags registered the options with a field only.
    if (const AnalysisOptionField* f = FindAnalysisOptionField(spec->key)) {
      SetAnalysisOptionField(value, f->field, header.mutable_options());
    }
  }
  return header;
}

absl::StatusOr<UploadSource> LoadUploadSource(const std::string& path, const UploadFlags& flags) {
  absl::StatusOr<UploadSource> source =
      IsDracoFolder(path) ? LoadDracoFolder(path) : LoadAndEncode(path, flags);
  if (!source.ok()) return NamingPath(source.status(), path);
  source->path = path;
  source->name = DefaultName(path);
  return source;
}

}  // namespace gallop::client
