#include "client/analyze_command.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/analysis_report.h"
#include "client/command_status.h"
#include "client/heatmap_png.h"
#include "client/method_flags.h"
#include "client/segmentation_ply.h"
#include "core/io/read_any.h"
#include "core/status_macros.h"

namespace gallop::client {
namespace {

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

std::string DescribeInputs(const std::vector<std::string>& inputs) {
  if (inputs.size() == 1) return inputs[0];
  return absl::StrCat(inputs.size(), " files (", inputs.front(), " ... ", inputs.back(), ")");
}

absl::StatusOr<DeformingMesh> ReadInputs(const std::vector<std::string>& inputs) {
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
  if (paths.size() == 1) return ReadDeformingMesh(paths[0]);
  return ReadDeformingMesh(absl::MakeConstSpan(paths));
}

}  // namespace

void AnalysisFlagSet::ApplyGiven(const AnalysisOptions& parsed, AnalysisOptions* target) const {
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0) b.copy(parsed, target);
  }
}

bool AnalysisFlagSet::AnyGiven() const {
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0) return true;
  }
  return false;
}

AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, AnalysisOptions& o) {
  AnalysisFlagSet set;
  auto bind = [&set](CLI::Option* option, void (*copy)(const AnalysisOptions&, AnalysisOptions*)) {
    set.bindings_.push_back({option, copy});
  };
  bind(
      cmd->add_option("--theta1", o.temporal.theta1, "Temporal threshold rho = theta1 * max Ds")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str(),
      [](const AnalysisOptions& f, AnalysisOptions* t) { t->temporal.theta1 = f.temporal.theta1; });
  bind(
      cmd->add_option("--theta2", o.temporal.theta2,
                      "Temporal segments shorter than theta2 * frames are merged")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str(),
      [](const AnalysisOptions& f, AnalysisOptions* t) { t->temporal.theta2 = f.temporal.theta2; });
  bind(cmd->add_option("--tau-s", o.spatiotemporal.tau_s,
                       "A voxel is deformed when its normalized previous-pose strain >= tau_s")
           ->check(CLI::Range(0.0, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.tau_s = f.spatiotemporal.tau_s;
       });
  bind(cmd->add_option("--min-segment-voxels", o.spatiotemporal.min_segment_voxels,
                       "Drop deformed components with fewer voxels than this (0 keeps all)")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.min_segment_voxels = f.spatiotemporal.min_segment_voxels;
       });
  bind(cmd->add_option("--fill-holes-fraction", o.spatiotemporal.fill_holes_fraction,
                       "Extension (0 = SPEC): add enclosed rigid pieces up to this fraction of the "
                       "triangles to each deformed footprint")
           ->check(CLI::Range(0.0, 0.999999))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.fill_holes_fraction = f.spatiotemporal.fill_holes_fraction;
       });
  bind(cmd->add_option("--min-segment-fraction", o.spatiotemporal.min_segment_fraction,
                       "Extension (0 = SPEC): also drop components with fewer voxels than this "
                       "fraction of frames x triangles")
           ->check(CLI::Range(0.0, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.min_segment_fraction = f.spatiotemporal.min_segment_fraction;
       });
  bind(cmd->add_option("--hysteresis-ratio", o.spatiotemporal.hysteresis_ratio,
                       "Extension (1 = SPEC): voxels >= ratio * tau_s join components that reach "
                       "tau_s")
           ->check(CLI::Range(1e-9, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.hysteresis_ratio = f.spatiotemporal.hysteresis_ratio;
       });
  bind(cmd->add_flag("--temporal-first,!--no-temporal-first",
                     o.spatiotemporal.split_at_temporal_boundaries,
                     "Extension (off = SPEC): no spatio-temporal segment crosses a temporal "
                     "segment boundary"),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.split_at_temporal_boundaries =
             f.spatiotemporal.split_at_temporal_boundaries;
       });
  bind(cmd->add_option("--min-key-frame-fraction", o.graph.min_key_frame_fraction,
                       "Extension (0 = SPEC): key frames shorter than this fraction of the frames "
                       "are absorbed into their neighbour")
           ->check(CLI::Range(0.0, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.min_key_frame_fraction = f.graph.min_key_frame_fraction;
       });
  bind(cmd->add_flag("--local-footprints,!--no-local-footprints", o.graph.local_footprints,
                     "Extension (off = SPEC): a deformed node holds only the triangles its "
                     "components hold during the key frame"),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.local_footprints = f.graph.local_footprints;
       });
  bind(cmd->add_option("--hole-fraction", o.graph.hole_fraction,
                       "Extension (0 = SPEC), with --local-footprints: rigid regions up to this "
                       "fraction of the triangles touching a deformed node join it")
           ->check(CLI::Range(0.0, 0.999999))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.hole_fraction = f.graph.hole_fraction;
       });
  bind(cmd->add_flag("--merge-isomorphic-key-frames,!--no-merge-isomorphic-key-frames",
                     o.graph.merge_isomorphic_key_frames,
                     "Extension (off = SPEC): consecutive key frames with isomorphic graphs become "
                     "one"),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.merge_isomorphic_key_frames = f.graph.merge_isomorphic_key_frames;
       });
  bind(cmd->add_option("--min-footprint-fraction", o.spatiotemporal.min_footprint_fraction,
                       "Extension (0 = SPEC): drop components whose footprint is smaller than "
                       "this fraction of the triangles")
           ->check(CLI::Range(0.0, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.min_footprint_fraction = f.spatiotemporal.min_footprint_fraction;
       });
  bind(cmd->add_option("--surface-smoothing", o.strain.surface_smoothing_iterations,
                       "Extension (0 = SPEC): Taubin smoothing iterations of every frame before "
                       "strains")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.surface_smoothing_iterations = f.strain.surface_smoothing_iterations;
       });
  bind(cmd->add_option("--temporal-smoothing", o.strain.temporal_smoothing_frames,
                       "Extension (0 = SPEC): Gaussian filter of vertex trajectories before "
                       "strains, standard deviation in frames")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.temporal_smoothing_frames = f.strain.temporal_smoothing_frames;
       });
  bind(cmd->add_option("--auto-smoothing-noise", o.strain.auto_smoothing_noise,
                       "Extension (0 = SPEC): choose --temporal-smoothing per animation, the "
                       "least at which the estimated strain noise-to-signal ratio is this or less")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.auto_smoothing_noise = f.strain.auto_smoothing_noise;
       });
  bind(cmd->add_option("--noise-floor", o.strain.noise_floor,
                       "Extension (0 = SPEC): subtract this times the median raw strain from "
                       "every strain before normalisation")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.noise_floor = f.strain.noise_floor;
       });
  bind(cmd->add_option("--rest-frame", o.strain.rest_frame,
                       "Reference frame of the rest-pose strains (temporal segmentation)")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.rest_frame = f.strain.rest_frame;
       });
  const std::map<std::string, StrainNormalization> normalizations = {
      {"gaussian", StrainNormalization::kGaussian},
      {"thesis", StrainNormalization::kThesisPrinted},
      {"none", StrainNormalization::kNone}};
  bind(cmd->add_option("--normalization", o.strain.normalization,
                       "Strain normalization: gaussian (SPEC), thesis (as printed), none (raw)")
           ->transform(CLI::CheckedTransformer(normalizations, CLI::ignore_case))
           ->default_str(NormalizationName(o.strain.normalization)),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.normalization = f.strain.normalization;
       });
  bind(cmd->add_option("--degenerate-ratio", o.strain.degenerate_area_ratio,
                       "Triangles with area below this times the mean frame-0 area get strain 0")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.degenerate_area_ratio = f.strain.degenerate_area_ratio;
       });
  return set;
}

CLI::App* AddAnalyzeCommand(CLI::App& app, AnalyzeFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "Segment one deforming mesh temporally and spatio-temporally and print its evolving graph");
  cmd->add_option("paths", flags.inputs,
                  "A folder of .obj or .drc frames, an .obj/.pc2 file, or a list of .drc files")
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

  cmd->add_option("--method", flags.method,
                  absl::StrCat("Method preset: ", absl::StrJoin(MethodNames(), ", "),
                               " (thesis = SPEC.md exactly); analysis flags and "
                               "--method-option override it"))
      ->capture_default_str();
  cmd->add_option("--method-option", flags.method_options,
                  "KEY=VALUE override of one option of the preset (repeatable), as in compare")
      ->type_name("KEY=VALUE");
  flags.analysis_flags = AddAnalysisFlags(cmd, flags.analysis);
  cmd->add_flag("-v,--verbose", flags.verbose, "Log each stage on stderr even when not a terminal");
  cmd->add_flag("-q,--quiet", flags.quiet, "Never log stages on stderr");
  return cmd;
}

bool ShouldLogStages(const AnalyzeFlags& flags) {
  if (flags.quiet) return false;
  return flags.verbose || ::isatty(STDERR_FILENO) == 1;
}

absl::Status RunAnalyze(const AnalyzeFlags& flags, std::ostream& out, std::ostream& log,
                        bool log_stages) {
  const std::string source = DescribeInputs(flags.inputs);
  if (log_stages) log << "gallop: reading " << source << " ..." << std::endl;
  const auto read_start = std::chrono::steady_clock::now();
  ASSIGN_OR_RETURN(const DeformingMesh mesh, ReadInputs(flags.inputs));
  const double read_ms = MillisecondsSince(read_start);
  if (log_stages) {
    log << absl::StrFormat("gallop:   read %d frames, %d vertices, %d triangles in %.1f ms\n",
                           mesh.num_frames(), mesh.num_vertices(), mesh.num_triangles(), read_ms)
        << std::flush;
  }
  MethodFlags method_flags;
  method_flags.method = flags.method;
  method_flags.method_options = flags.method_options;
  method_flags.analysis = flags.analysis;
  method_flags.analysis_flags = flags.analysis_flags;
  ASSIGN_OR_RETURN(const MethodOptions method, ResolveMethod(method_flags));
  const AnalysisOptions& options = method.analysis;
  if (absl::Status s = ValidateAnalysisOptions(options, mesh.num_frames()); !s.ok()) {
    return AsUsageError(
        absl::Status(s.code(), absl::StrCat("option for ", source, ": ", s.message())));
  }

  AnalysisStageCallback on_stage;
  if (log_stages) {
    on_stage = [&log](std::string_view stage, double ms) {
      log << absl::StrFormat("gallop:   %-22s %9.1f ms\n", std::string(stage), ms) << std::flush;
    };
  }
  const Analysis analysis = AnalyzeMesh(mesh, options, on_stage);

  if (!flags.ply_out.empty()) {
    ASSIGN_OR_RETURN(const std::vector<std::filesystem::path> files,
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
    RETURN_IF_ERROR(WriteHeatmapPng(flags.png_out, ds, heatmap));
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
