// What `gallop compare`, `gallop train` and `gallop rank` share: the method preset and its
// overrides on the command line (--method, --method-option, the analysis flags of `gallop
// analyze`), the expansion of corpus paths into animations, and reading plus analysing one
// animation with the stage log of `gallop analyze`.
#ifndef GALLOP_CLIENT_METHOD_FLAGS_H_
#define GALLOP_CLIENT_METHOD_FLAGS_H_

#include <CLI/App.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/analysis_flags.h"
#include "core/analysis_pipeline.h"
#include "core/graph.h"
#include "core/io/read_options.h"
#include "core/method.h"
#include "core/similarity/alignment.h"

namespace gallop::client {

struct MethodFlags {
  // Preset name for MethodByName: "default" (= "fused", the benchmark's best), "graphs" or
  // "thesis" (the thesis' method exactly).
  std::string method = "default";
  // KEY=VALUE overrides (SetMethodOption keys), applied after the preset, in order.
  std::vector<std::string> method_options;
  // The defaults the analysis flags show; only the flags actually given override the preset.
  AnalysisOptions analysis = DefaultMethod().analysis;
  AnalysisFlagSet analysis_flags;
  // --animation and --sample-rate (input_flags.h): how glTF inputs become frames.
  DeformingMeshReadOptions read;
  // Stage log on stderr: shown when stderr is a terminal, forced by verbose, hidden by quiet.
  bool verbose = false;
  bool quiet = false;
};

// Registers --method, --method-option, the analysis flags, the input flags, -v and -q on `cmd`,
// bound to
// `flags` (which must outlive parsing).
void AddMethodFlags(CLI::App* cmd, MethodFlags& flags);

// The preset, then each --method-option, then each analysis flag given. A usage error
// (command_status.h) naming the flag for an unknown preset or option or a value out of range
// (ValidateAnalysisOptions, ValidateMethodScore).
absl::StatusOr<MethodOptions> ResolveMethod(const MethodFlags& flags);

// Whether the stage log is on (stderr a terminal, verbose, quiet).
bool ShouldLogStages(const MethodFlags& flags);

// Checks `options` against `mesh` (a usage error naming `source` otherwise), then analyses it;
// with `log_stages`, logs the read (taking `read_ms`) and then each stage to `log`.
absl::StatusOr<Analysis> AnalyzeWithStageLog(const DeformingMesh& mesh, const std::string& source,
                                             double read_ms, const AnalysisOptions& options,
                                             std::ostream& log, bool log_stages);

// Each path names one animation, as `gallop analyze` reads it, except a folder that holds .pc2
// files: it stands for each .obj in it with a .pc2 of the same name (the layout of
// ../shared/data and of `gallop synth --out`), in name order. NOT_FOUND for a missing path,
// INVALID_ARGUMENT (usage) for an empty list.
absl::StatusOr<std::vector<std::string>> ExpandAnimationPaths(
    const std::vector<std::string>& paths);

// One animation read and analysed: what the model and the aligners need of it.
struct AnalyzedAnimation {
  std::string path;
  int frames = 0;
  int triangles = 0;
  std::vector<Graph> graphs;       // one per key frame
  std::vector<FrameRange> ranges;  // frame span of each key frame
  // Analysis::histograms: empty unless the method computes them.
  Eigen::MatrixXd histograms;
  // The frame rate the analysis used (AnalysisOptions::frame_rate), frames per second.
  double frame_rate = 0;
  // The evolving graph's key frames (with node_of_triangle, for colouring); only when
  // ReadAndAnalyze() was asked to keep them, else empty.
  std::vector<KeyFrame> key_frames;
  double read_ms = 0;
  double analysis_ms = 0;
};

// Reads `path` (ReadDeformingMesh with `read`), checks `options` against its frame count and
// analyses it.
// With `log_stages`, logs the read and each stage to `log`. Errors name the file: NOT_FOUND,
// the reader's status, or a usage error for options the mesh cannot accept. With
// `keep_key_frames` the result holds the evolving graph's key frames too.
absl::StatusOr<AnalyzedAnimation> ReadAndAnalyze(const std::string& path,
                                                 const DeformingMeshReadOptions& read,
                                                 const AnalysisOptions& options, std::ostream& log,
                                                 bool log_stages, bool keep_key_frames = false);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_METHOD_FLAGS_H_
