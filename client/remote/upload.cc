#include "client/remote/upload.h"

#include <CLI/CLI.hpp>
#include <filesystem>
#include <system_error>

#include "absl/strings/match.h"
#include "client/input_flags.h"
#include "core/io/draco_frames.h"
#include "core/io/file_util.h"
#include "core/io/read_any.h"
#include "core/status_util.h"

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
  cmd->add_option_function<double>(
         "--theta1", [&flags](const double& v) { flags.theta1 = v; },
         "Temporal threshold factor (server default 0.6)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option_function<double>(
         "--theta2", [&flags](const double& v) { flags.theta2 = v; },
         "Shortest temporal segment as a fraction of the frames (server default 0.02)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option_function<double>(
         "--tau-s", [&flags](const double& v) { flags.tau_s = v; },
         "Deformed-voxel strain threshold (server default 0.5)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option_function<int64_t>(
         "--min-segment-voxels", [&flags](const int64_t& v) { flags.min_segment_voxels = v; },
         "Drop deformed components smaller than this (server default 0)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option_function<int>(
         "--rest-frame", [&flags](const int& v) { flags.rest_frame = v; },
         "Reference frame of the rest-pose strains (server default 0)")
      ->check(CLI::NonNegativeNumber);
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
  v1::AnalysisOptions& o = *header.mutable_options();
  if (flags.theta1) o.set_theta1(*flags.theta1);
  if (flags.theta2) o.set_theta2(*flags.theta2);
  if (flags.tau_s) o.set_tau_s(*flags.tau_s);
  if (flags.min_segment_voxels) o.set_min_segment_voxels(*flags.min_segment_voxels);
  if (flags.rest_frame) o.set_rest_frame(*flags.rest_frame);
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
