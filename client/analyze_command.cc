#include "client/analyze_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "client/analysis_report.h"
#include "client/command_status.h"
#include "client/heatmap_png.h"
#include "client/method_flags.h"
#include "client/segmentation_ply.h"
#include "core/io/read_any.h"
#include "core/status_macros.h"
#include "core/timing.h"

namespace gallop::client {
namespace {

std::string DescribeInputs(const std::vector<std::string>& inputs) {
  if (inputs.size() == 1) return inputs[0];
  return absl::StrCat(inputs.size(), " files (", inputs.front(), " ... ", inputs.back(), ")");
}

absl::StatusOr<DeformingMesh> ReadInputs(const std::vector<std::string>& inputs,
                                         const DeformingMeshReadOptions& read) {
  if (inputs.empty()) return UsageError("analyze: no input path given");
  std::vector<std::filesystem::path> paths;
  paths.reserve(inputs.size());
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (!std::filesystem::exists(input, ec)) {
      return absl::NotFoundError(absl::StrCat("input not found: ", input));
    }
    paths.emplace_back(input);
  }
  if (paths.size() == 1) return ReadDeformingMesh(paths[0], read);
  return ReadDeformingMesh(absl::MakeConstSpan(paths));
}

}  // namespace

CLI::App* AddAnalyzeCommand(CLI::App& app, AnalyzeFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "Segment one deforming mesh temporally and spatio-temporally and print its evolving graph");
  cmd->add_option("paths", flags.inputs,
                  "A folder of .obj, .ply or .drc frames, an .obj with its .pc2 or .mdd, a list "
                  "of .drc files, or a .gltf/.glb or .fbx file")
      ->required()
      ->type_name("PATH");
  cmd->add_flag("--json", flags.json, "Print one JSON document instead of the text summary");
  cmd->add_flag("--brief", flags.brief,
                "Print one table row (name, frames, triangles, segments, key frames, nodes per "
                "graph, time)")
      ->excludes("--json");
  cmd->add_flag("--brief-header", flags.brief_header, "With --brief: print the header line first")
      ->needs("--brief");
  cmd->add_option("--ply-out", flags.ply_out,
                  "Write one PLY per key frame, coloured by spatial segment, into DIR")
      ->type_name("DIR");
  cmd->add_option("--png-out", flags.png_out,
                  "Write the temporal dissimilarity matrix Ds as a heatmap PNG")
      ->type_name("FILE");

  AddMethodFlags(cmd, flags.method);
  return cmd;
}

bool ShouldLogStages(const AnalyzeFlags& flags) { return ShouldLogStages(flags.method); }

absl::Status RunAnalyze(const AnalyzeFlags& flags, std::ostream& out, std::ostream& log,
                        bool log_stages) {
  const std::string source = DescribeInputs(flags.inputs);
  if (log_stages) log << "gallop: reading " << source << " ..." << std::endl;
  const auto read_start = std::chrono::steady_clock::now();
  GALLOP_ASSIGN_OR_RETURN(const DeformingMesh mesh, ReadInputs(flags.inputs, flags.method.read));
  const double read_ms = MillisecondsSince(read_start);
  GALLOP_ASSIGN_OR_RETURN(const MethodOptions method, ResolveMethod(flags.method));
  GALLOP_ASSIGN_OR_RETURN(
      const Analysis analysis,
      AnalyzeWithStageLog(mesh, source, read_ms, method.analysis, log, log_stages));

  if (!flags.ply_out.empty()) {
    GALLOP_ASSIGN_OR_RETURN(const std::vector<std::filesystem::path> files,
                            WriteKeyFramePlys(flags.ply_out, mesh, analysis.graph));
    if (log_stages) {
      log << "gallop:   wrote " << files.size() << " PLY files to " << flags.ply_out << std::endl;
    }
  }
  if (!flags.png_out.empty()) {
    HeatmapOptions heatmap;
    // Ds(p,p) is 0 by definition and no candidate; scaling by the off-diagonal range keeps it
    // from flattening the contrast between the windows that matter.
    const Eigen::MatrixXd& ds = analysis.temporal.ds;
    if (ds.rows() >= 2) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int p = 0; p < ds.rows(); ++p) {
        for (int q = 0; q < ds.cols(); ++q) {
          if (p == q) continue;
          lo = std::min(lo, ds(p, q));
          hi = std::max(hi, ds(p, q));
        }
      }
      heatmap.min_value = lo;
      heatmap.max_value = hi;
    }
    for (int k = 1; k < analysis.temporal.num_segments(); ++k) {
      heatmap.row_markers.push_back(analysis.temporal.boundaries[k]);
      heatmap.column_markers.push_back(analysis.temporal.boundaries[k]);
    }
    heatmap.annotations.enabled = true;
    heatmap.annotations.title =
        absl::StrCat("Ds of ", std::filesystem::path(flags.inputs.front()).stem().string(),
                     ": dark = alike, white lines = segment boundaries");
    heatmap.annotations.row_axis = "frame";
    heatmap.annotations.column_axis = "frame";
    heatmap.annotations.value_name = "Ds";
    GALLOP_RETURN_IF_ERROR(WriteHeatmapPng(flags.png_out, ds, heatmap));
    if (log_stages) log << "gallop:   wrote " << flags.png_out << std::endl;
  }

  const ReportContext context{source, read_ms};
  if (flags.brief) {
    if (flags.brief_header) out << FormatBriefHeader();
    out << FormatAnalysisBrief(analysis, context);
  } else if (flags.json) {
    out << AnalysisToJson(analysis, context).dump(2) << "\n";
  } else {
    out << FormatAnalysisText(analysis, context);
  }
  out.flush();
  return absl::OkStatus();
}

}  // namespace gallop::client
