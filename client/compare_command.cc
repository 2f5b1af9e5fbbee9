#include "client/compare_command.h"

#include <CLI/CLI.hpp>
#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/command_status.h"
#include "client/heatmap_png.h"
#include "core/analysis/strain_histograms.h"
#include "core/histogram_channel.h"
#include "core/io/file_util.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "core/timing.h"

namespace gallop::client {
namespace {

using Clock = std::chrono::steady_clock;

// Every frame of [0, frames) as a range of its own, so MatchedFrameRanges can read a frame-level
// warping path.
std::vector<FrameRange> SingleFrames(int frames) {
  std::vector<FrameRange> ranges(static_cast<size_t>(frames));
  for (int f = 0; f < frames; ++f) ranges[f] = {f, f};
  return ranges;
}

struct Comparison {
  CompareReport report;
  // Smith-Waterman key-frame pairs, and the key-frame distance matrix when it was needed.
  std::vector<std::pair<int, int>> sw_pairs;
  std::optional<Eigen::MatrixXd> key_distance;
};

absl::StatusOr<Comparison> Compare(const AnalyzedAnimation& a, const AnalyzedAnimation& b,
                                   const MethodOptions& method, const MotionModel* model,
                                   Aligner aligner, bool need_key_distance) {
  Comparison c;
  CompareReport& r = c.report;
  r.a = a.path;
  r.b = b.path;
  r.method = method.name;
  r.mode = model ? "model" : "pairwise";
  r.aligner = AlignerName(aligner);
  r.frames_a = a.frames;
  r.frames_b = b.frames;
  r.key_frames_a = static_cast<int>(a.graphs.size());
  r.key_frames_b = static_cast<int>(b.graphs.size());

  // In model mode the distances must be the model's own (its prototypes were embedded with
  // them); the cache is shared by the labelling and the DTW matrix.
  GedCache cache(model ? model->options().ged : method.model.ged);
  auto start = Clock::now();
  ScoringScheme scoring;
  // The model whose frame codebook, if any, scores the histogram channel.
  std::shared_ptr<const MotionModel> pair_model;
  if (model) {
    r.labels_a = model->Label(a.graphs, &cache);
    r.labels_b = model->Label(b.graphs, &cache);
    scoring = model->scoring();
    r.num_clusters = model->num_clusters();
  } else {
    GALLOP_ASSIGN_OR_RETURN(PairwiseLabels labels,
                            LabelPair(a.graphs, b.graphs, method.model, &cache,
                                      std::vector<Eigen::MatrixXd>{a.histograms, b.histograms}));
    pair_model = std::move(labels.model);
    r.labels_a = std::move(labels.a);
    r.labels_b = std::move(labels.b);
    scoring = std::move(labels.scoring);
    r.num_clusters = static_cast<int>(scoring.substitution.rows());
  }
  r.timings_ms.emplace_back(model ? "labelling" : "pairwise_model", MillisecondsSince(start));

  start = Clock::now();
  const Similarity s = ComputeSimilarity(r.labels_a, r.labels_b, scoring);
  r.rho = s.rho;
  r.delta_ab = s.delta_ab;
  r.delta_aa = s.delta_aa;
  r.delta_bb = s.delta_bb;
  c.sw_pairs = s.alignment.pairs;
  r.score = r.rho;
  if (method.histogram_weight > 0) {
    r.histogram_affinity = HistogramChannelAffinity(a.histograms, a.frame_rate, b.histograms,
                                                    b.frame_rate, model ? model : pair_model.get());
    r.score = MotionScore(method, r.rho, *r.histogram_affinity);
  }
  r.timings_ms.emplace_back("smith_waterman", MillisecondsSince(start));

  if (aligner == Aligner::kSmithWaterman) {
    r.matched_frames = MatchedFrameRanges(a.ranges, b.ranges, s.alignment.pairs);
  }
  if (aligner != Aligner::kSmithWaterman || need_key_distance) {
    start = Clock::now();
    c.key_distance = cache.Matrix(a.graphs, b.graphs);
    r.timings_ms.emplace_back("key_frame_distances", MillisecondsSince(start));
  }
  if (aligner != Aligner::kSmithWaterman) {
    start = Clock::now();
    const Eigen::MatrixXd frame_distance = FrameDistanceMatrix(*c.key_distance, a.ranges, b.ranges);
    const WarpingPath path =
        aligner == Aligner::kDtw ? AlignDtw(frame_distance) : AlignMdtw(frame_distance);
    r.dtw_distance = path.pairs.empty() ? 0.0 : path.cost / static_cast<double>(path.pairs.size());
    r.matched_frames =
        MatchedFrameRanges(SingleFrames(a.frames), SingleFrames(b.frames), path.pairs);
    r.timings_ms.emplace_back(AlignerName(aligner), MillisecondsSince(start));
  }
  return c;
}

// The Smith-Waterman key-frame pairs as a polyline through frame cells: each matched key-frame
// pair runs from its first frames to its last frames.
std::vector<std::pair<int, int>> SmithWatermanFrameCells(
    const std::vector<std::pair<int, int>>& pairs, const std::vector<FrameRange>& a,
    const std::vector<FrameRange>& b) {
  std::vector<std::pair<int, int>> cells;
  for (const auto& [i, j] : pairs) {
    cells.emplace_back(a[i].first, b[j].first);
    if (a[i].last != a[i].first || b[j].last != b[j].first) {
      cells.emplace_back(a[i].last, b[j].last);
    }
  }
  return cells;
}

absl::Status WriteAlignmentPng(const std::string& file, const AnalyzedAnimation& a,
                               const AnalyzedAnimation& b, const Comparison& c) {
  const Eigen::MatrixXd frames = FrameDistanceMatrix(*c.key_distance, a.ranges, b.ranges);
  HeatmapOptions options;
  // Blue (alike) to red (different), as the thesis draws them.
  options.colormap = Colormap::kBlueRed;
  options.min_value = 0;
  options.max_value = std::max(1e-9, frames.maxCoeff());
  HeatmapPath sw{
      SmithWatermanFrameCells(c.sw_pairs, a.ranges, b.ranges), {0, 0, 0}, "Smith-Waterman"};
  HeatmapPath dtw{AlignDtw(frames).pairs, {0, 170, 0}, "DTW"};
  HeatmapPath mdtw{AlignMdtw(frames).pairs, {255, 0, 255}, "mDTW"};
  options.paths = {std::move(dtw), std::move(mdtw), std::move(sw)};
  options.annotations.enabled = true;
  options.annotations.title = "Key-frame graph distance per frame pair: blue = alike";
  options.annotations.row_axis = "A frame";
  options.annotations.column_axis = "B frame";
  options.annotations.value_name = "distance";
  return WriteHeatmapPng(file, frames, options);
}

absl::StatusOr<MotionModel> ReadModel(const std::string& path) {
  GALLOP_ASSIGN_OR_RETURN(const std::string blob, ReadFileToString(path));
  absl::StatusOr<MotionModel> model = MotionModel::Deserialize(blob);
  if (!model.ok()) {
    return Annotate(model.status(), path);
  }
  return model;
}

}  // namespace

const char* AlignerName(Aligner aligner) {
  switch (aligner) {
    case Aligner::kSmithWaterman:
      return "sw";
    case Aligner::kDtw:
      return "dtw";
    case Aligner::kMdtw:
      return "mdtw";
  }
  return "sw";
}

CLI::App* AddCompareCommand(CLI::App& app, CompareFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "compare", "Say how alike the motions of two animations are (rho) and which frames match");
  cmd->add_option("a", flags.a, "First animation (any form `gallop analyze` reads)")
      ->required()
      ->type_name("A");
  cmd->add_option("b", flags.b, "Second animation")->required()->type_name("B");
  cmd->add_option("--model", flags.model,
                  "Model mode: label both with this model (from `gallop train`); default: "
                  "pairwise mode, a model fitted on the two animations alone")
      ->type_name("FILE");
  const std::map<std::string, Aligner> aligners = {
      {"sw", Aligner::kSmithWaterman}, {"dtw", Aligner::kDtw}, {"mdtw", Aligner::kMdtw}};
  cmd->add_option("--aligner", flags.aligner,
                  "Alignment giving the matched frames: sw (Smith-Waterman), dtw, mdtw (DTW with "
                  "both ends forced); rho is always Smith-Waterman's")
      ->transform(CLI::CheckedTransformer(aligners, CLI::ignore_case))
      ->default_str("sw");
  cmd->add_flag("--json", flags.json, "Print one JSON document instead of the text summary");
  cmd->add_option("--png-out", flags.png_out,
                  "Write the frame distance matrix (key-frame edit distances; rows A, columns B; "
                  "blue alike, red different) with the Smith-Waterman (black), DTW (green) and "
                  "mDTW (magenta) paths")
      ->type_name("FILE");
  AddMethodFlags(cmd, flags.method);
  return cmd;
}

absl::StatusOr<CompareReport> CompareAnimations(const AnalyzedAnimation& a,
                                                const AnalyzedAnimation& b,
                                                const MethodOptions& method,
                                                const MotionModel* model, Aligner aligner) {
  GALLOP_ASSIGN_OR_RETURN(Comparison c, Compare(a, b, method, model, aligner, false));
  return std::move(c.report);
}

absl::Status RunCompare(const CompareFlags& flags, std::ostream& out, std::ostream& log) {
  const auto start = Clock::now();
  GALLOP_ASSIGN_OR_RETURN(const MethodOptions method, ResolveMethod(flags.method));
  const bool log_stages = ShouldLogStages(flags.method);
  std::optional<MotionModel> model;
  double model_ms = 0;
  if (!flags.model.empty()) {
    const auto model_start = Clock::now();
    GALLOP_ASSIGN_OR_RETURN(model, ReadModel(flags.model));
    model_ms = MillisecondsSince(model_start);
  }
  GALLOP_ASSIGN_OR_RETURN(
      const AnalyzedAnimation a,
      ReadAndAnalyze(flags.a, flags.method.read, method.analysis, log, log_stages));
  GALLOP_ASSIGN_OR_RETURN(
      const AnalyzedAnimation b,
      ReadAndAnalyze(flags.b, flags.method.read, method.analysis, log, log_stages));
  GALLOP_ASSIGN_OR_RETURN(Comparison c, Compare(a, b, method, model ? &*model : nullptr,
                                                flags.aligner, !flags.png_out.empty()));
  CompareReport& report = c.report;
  report.model = flags.model;
  Timings timings = {{"read_a", a.read_ms},
                     {"analysis_a", a.analysis_ms},
                     {"read_b", b.read_ms},
                     {"analysis_b", b.analysis_ms}};
  if (model) timings.emplace_back("read_model", model_ms);
  timings.insert(timings.end(), report.timings_ms.begin(), report.timings_ms.end());
  if (!flags.png_out.empty()) {
    const auto png_start = Clock::now();
    GALLOP_RETURN_IF_ERROR(WriteAlignmentPng(flags.png_out, a, b, c));
    timings.emplace_back("png", MillisecondsSince(png_start));
    if (log_stages) log << "gallop:   wrote " << flags.png_out << std::endl;
  }
  timings.emplace_back("total", MillisecondsSince(start));
  report.timings_ms = std::move(timings);
  if (flags.json) {
    out << CompareToJson(report).dump(2) << "\n";
  } else {
    out << FormatCompareText(report);
  }
  out.flush();
  return absl::OkStatus();
}

}  // namespace gallop::client
