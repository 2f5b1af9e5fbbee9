#include "client/method_flags.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/command_status.h"
#include "client/input_flags.h"
#include "core/io/file_util.h"
#include "core/io/read_any.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "core/timing.h"

namespace gallop::client {

void AddMethodFlags(CLI::App* cmd, MethodFlags& flags) {
  cmd->add_option("--method", flags.method,
                  absl::StrCat("Method preset: ", absl::StrJoin(MethodNames(), ", "),
                               " (thesis = the thesis' method exactly); analysis flags and "
                               "--method-option override it"))
      ->capture_default_str();
  cmd->add_option("--method-option", flags.method_options,
                  absl::StrCat("KEY=VALUE override of one option of the preset (repeatable); "
                               "keys: ",
                               absl::StrJoin(MethodOptionKeys(), ", ")))
      ->type_name("KEY=VALUE");
  flags.analysis_flags = AddAnalysisFlags(cmd, flags.analysis);
  AddInputFlags(cmd, flags.read);
  cmd->add_flag("-v,--verbose", flags.verbose, "Log each stage on stderr even when not a terminal");
  cmd->add_flag("-q,--quiet", flags.quiet, "Never log stages on stderr");
}

absl::StatusOr<MethodOptions> ResolveMethod(const MethodFlags& flags) {
  absl::StatusOr<MethodOptions> method = MethodByName(flags.method);
  if (!method.ok()) return UsageError(absl::StrCat("--method: ", method.status().message()));
  for (const std::string& option : flags.method_options) {
    if (absl::Status s = SetMethodOption(option, &*method); !s.ok()) {
      return UsageError(absl::StrCat("--method-option: ", s.message()));
    }
  }
  if (flags.analysis_flags.AnyGiven()) {
    flags.analysis_flags.ApplyGiven(&method->analysis);
    method->name = "custom";
  }
  // rest_frame is checked per animation, against its frame count.
  if (absl::Status s =
          ValidateAnalysisOptions(method->analysis, method->analysis.strain.rest_frame + 1);
      !s.ok()) {
    return UsageError(s.message());
  }
  if (absl::Status s = ValidateMethodScore(*method); !s.ok()) return UsageError(s.message());
  return method;
}

bool ShouldLogStages(const MethodFlags& flags) {
  if (flags.quiet) return false;
  return flags.verbose || ::isatty(STDERR_FILENO) == 1;
}

absl::StatusOr<std::vector<std::string>> ExpandAnimationPaths(
    const std::vector<std::string>& paths) {
  if (paths.empty()) return UsageError("no animation path given");
  std::vector<std::string> out;
  for (const std::string& path : paths) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      return absl::NotFoundError(absl::StrCat("input not found: ", path));
    }
    if (!std::filesystem::is_directory(path, ec)) {
      out.push_back(path);
      continue;
    }
    std::vector<std::filesystem::path> objs;
    bool has_pc2 = false;
    for (std::filesystem::directory_iterator it(path, ec), end; !ec && it != end;
         it.increment(ec)) {
      if (!it->is_regular_file(ec)) continue;
      if (HasExtension(it->path(), ".pc2")) has_pc2 = true;
      if (HasExtension(it->path(), ".obj")) objs.push_back(it->path());
    }
    if (ec) return absl::ErrnoToStatus(ec.value(), absl::StrCat(path, ": cannot list"));
    if (!has_pc2) {
      out.push_back(path);  // one animation: a folder of frames
      continue;
    }
    std::sort(objs.begin(), objs.end());
    for (const std::filesystem::path& obj : objs) {
      std::filesystem::path pc2 = obj;
      pc2.replace_extension(".pc2");
      if (std::filesystem::exists(pc2, ec)) out.push_back(obj.string());
    }
  }
  return out;
}

absl::StatusOr<Analysis> AnalyzeWithStageLog(const DeformingMesh& mesh, const std::string& source,
                                             double read_ms, const AnalysisOptions& options,
                                             std::ostream& log, bool log_stages) {
  if (log_stages) {
    log << absl::StrFormat("gallop:   read %d frames, %d vertices, %d triangles in %.1f ms\n",
                           mesh.num_frames(), mesh.num_vertices(), mesh.num_triangles(), read_ms)
        << std::flush;
  }
  if (absl::Status s = ValidateAnalysisOptions(options, mesh.num_frames()); !s.ok()) {
    return AsUsageError(Annotate(s, absl::StrCat("option for ", source)));
  }
  AnalysisStageCallback on_stage;
  if (log_stages) {
    on_stage = [&log](std::string_view stage, double ms) {
      log << absl::StrFormat("gallop:   %-22s %9.1f ms\n", std::string(stage), ms) << std::flush;
    };
  }
  return AnalyzeMesh(mesh, options, on_stage);
}

absl::StatusOr<AnalyzedAnimation> ReadAndAnalyze(const std::string& path,
                                                 const DeformingMeshReadOptions& read,
                                                 const AnalysisOptions& options, std::ostream& log,
                                                 bool log_stages, bool keep_key_frames) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return absl::NotFoundError(absl::StrCat("input not found: ", path));
  }
  if (log_stages) log << "gallop: reading " << path << " ..." << std::endl;
  const auto read_start = std::chrono::steady_clock::now();
  GALLOP_ASSIGN_OR_RETURN(const DeformingMesh mesh, ReadDeformingMesh(path, read));
  AnalyzedAnimation out;
  out.path = path;
  out.read_ms = MillisecondsSince(read_start);
  out.frames = mesh.num_frames();
  out.triangles = mesh.num_triangles();
  GALLOP_ASSIGN_OR_RETURN(const Analysis analysis,
                          AnalyzeWithStageLog(mesh, path, out.read_ms, options, log, log_stages));
  out.analysis_ms = analysis.timings.total_ms();
  out.graphs = KeyFrameGraphs(analysis.graph);
  out.ranges = KeyFrameRanges(analysis.graph);
  out.histograms = analysis.histograms;
  out.frame_rate = options.frame_rate;
  if (keep_key_frames) out.key_frames = analysis.graph.key_frames;
  return out;
}

}  // namespace gallop::client
