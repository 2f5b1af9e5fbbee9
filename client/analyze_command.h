// `gallop analyze PATH...`: reads one deforming mesh in any supported form, runs the analysis of
// docs/method.md (as the chosen method preset sets it up) and prints a summary (text or
// JSON), optionally writing one coloured PLY per key frame and the temporal dissimilarity matrix as
// a PNG.
#ifndef GALLOP_CLIENT_ANALYZE_COMMAND_H_
#define GALLOP_CLIENT_ANALYZE_COMMAND_H_

#include <CLI/App.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/method_flags.h"

namespace gallop::client {

struct AnalyzeFlags {
  // One folder of .obj or .drc frames, one .obj (with its .pc2 beside it) or .pc2 file, or a list
  // of .drc files (one per frame, in order), or one .gltf/.glb or .fbx file.
  std::vector<std::string> inputs;
  // Print one JSON document (analysis_report.h) instead of the text summary.
  bool json = false;
  // Print one table row (FormatAnalysisBrief) instead; with brief_header, the header line first.
  bool brief = false;
  bool brief_header = false;
  // When not empty: folder receiving one PLY per key frame (segmentation_ply.h).
  std::string ply_out;
  // When not empty: PNG file receiving the Ds matrix with the temporal boundaries marked.
  std::string png_out;
  // The method preset, its overrides and the analysis flags (as compare, train and rank take
  // them), -v and -q.
  MethodFlags method;
};

// Registers the subcommand and its flags (the analysis options of docs/method.md#parameters among
// them) on `app`, bound to `flags`, which must outlive parsing. Returns the subcommand.
CLI::App* AddAnalyzeCommand(CLI::App& app, AnalyzeFlags& flags);

// Runs the command: the report goes to `out`, the stage log (when `log_stages`) to `log`.
// Errors name the file at fault: NOT_FOUND for a missing input, the reader's status for a corrupt
// one, a usage error (command_status.h) for options the input cannot accept.
absl::Status RunAnalyze(const AnalyzeFlags& flags, std::ostream& out, std::ostream& log,
                        bool log_stages);

// Whether the stage log is on for `flags` in this process (stderr a terminal, verbose, quiet).
bool ShouldLogStages(const AnalyzeFlags& flags);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_ANALYZE_COMMAND_H_
