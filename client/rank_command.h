// `gallop rank QUERY PATH... --model model.bin`: ranks a corpus of animations by how alike their
// motions are to the query's, offline (the twin of the service's query): every animation is
// analysed under the method, labelled by the model (no refit) and aligned with the query by
// Smith-Waterman; results come best first by rho. Without --model a model is trained on the
// corpus for this run (the query stays out of it, as in the service).
#ifndef GALLOP_CLIENT_RANK_COMMAND_H_
#define GALLOP_CLIENT_RANK_COMMAND_H_

#include <CLI/App.hpp>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "client/method_flags.h"
#include "client/similarity_report.h"
#include "core/similarity/motion_model.h"

namespace gallop::client {

struct RankFlags {
  std::string query;
  // Corpus animations (a folder holding .pc2 files stands for each .obj + .pc2 pair in it).
  std::vector<std::string> corpus;
  // Model file; empty = train one on the corpus.
  std::string model;
  // Print only the best `top` results (0 = all).
  int top = 0;
  bool json = false;
  // Folder to write the match viewer into (match_viewer.h); empty = none.
  std::string html_out;
  MethodFlags method;
};

// Registers the subcommand and its flags on `app`, bound to `flags` (which must outlive
// parsing). Returns the subcommand.
CLI::App* AddRankCommand(CLI::App& app, RankFlags& flags);

// Labels `query` and every corpus entry with `model` and returns the entries best first (by
// `method`'s MotionScore, ties in corpus order), each with its deltas and matched frames (query
// frames as `a`); with method.histogram_weight > 0 the animations must carry their histograms.
// No I/O; the report's query, results and clusters are filled, not method or timings.
RankReport RankCorpus(const AnalyzedAnimation& query, const std::vector<AnalyzedAnimation>& corpus,
                      const MotionModel& model, const MethodOptions& method);

// Writes the match viewer of `report` (results best first, as RankCorpus returns them) into
// `dir`: the query and its best kMaxMatchPanels matches, each mesh read again from its path and
// coloured by the key frames of its entry in `query`/`corpus` (read with keep_key_frames).
// Errors: the reader's, and WriteMatchViewer's.
absl::Status WriteRankViewer(const std::filesystem::path& dir, const RankReport& report,
                             const AnalyzedAnimation& query,
                             const std::vector<AnalyzedAnimation>& corpus);

// Runs the command: the ranking goes to `out`, the stage log (when enabled) to `log`. Errors as
// RunCompare.
absl::Status RunRank(const RankFlags& flags, std::ostream& out, std::ostream& log);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_RANK_COMMAND_H_
