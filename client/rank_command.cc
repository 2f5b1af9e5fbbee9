#include "client/rank_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "client/command_status.h"
#include "client/match_viewer.h"
#include "client/train_command.h"
#include "core/analysis/strain_histograms.h"
#include "core/histogram_channel.h"
#include "core/io/file_util.h"
#include "core/io/read_any.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "core/timing.h"

namespace gallop::client {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

CLI::App* AddRankCommand(CLI::App& app, RankFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "rank", "Rank a corpus of animations by how alike their motions are to a query's");
  cmd->add_option("query", flags.query, "The query animation")->required()->type_name("QUERY");
  cmd->add_option("paths", flags.corpus,
                  "Corpus animations; a folder holding .pc2 files stands for each .obj + .pc2 "
                  "pair in it")
      ->required()
      ->type_name("PATH");
  cmd->add_option("--model", flags.model,
                  "Model file (from `gallop train`, same method); default: train one on the "
                  "corpus for this run")
      ->type_name("FILE");
  cmd->add_option("--top", flags.top, "Show only the best N results (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--json", flags.json, "Print one JSON document instead of the table");
  cmd->add_option("--html-out", flags.html_out,
                  "Also write a page showing the query and its best matches as meshes playing "
                  "in sync (DIR/index.html; opens from the folder, no server)")
      ->type_name("DIR");
  AddMethodFlags(cmd, flags.method);
  return cmd;
}

RankReport RankCorpus(const AnalyzedAnimation& query, const std::vector<AnalyzedAnimation>& corpus,
                      const MotionModel& model, const MethodOptions& method) {
  GedCache cache(model.options().ged);
  RankReport report;
  report.query = query.path;
  report.query_key_frames = static_cast<int>(query.graphs.size());
  report.num_clusters = model.num_clusters();
  const std::vector<int> query_labels = model.Label(query.graphs, &cache);
  HistogramChannel channel(query.histograms, query.frame_rate, &model);
  for (const AnalyzedAnimation& entry : corpus) {
    const std::vector<int> labels = model.Label(entry.graphs, &cache);
    const Similarity s = ComputeSimilarity(query_labels, labels, model.scoring());
    RankResult r;
    r.path = entry.path;
    r.key_frames = static_cast<int>(entry.graphs.size());
    r.rho = s.rho;
    r.delta_ab = s.delta_ab;
    r.delta_aa = s.delta_aa;
    r.delta_bb = s.delta_bb;
    r.score = r.rho;
    if (method.histogram_weight > 0) {
      r.histogram_affinity = channel.Affinity(entry.histograms, entry.frame_rate).value();
      r.score = MotionScore(method, r.rho, *r.histogram_affinity);
    }
    r.matched_frames = MatchedFrameRanges(query.ranges, entry.ranges, s.alignment.pairs);
    report.results.push_back(std::move(r));
  }
  SortRankResults(&report.results);
  return report;
}

absl::Status WriteRankViewer(const std::filesystem::path& dir, const RankReport& report,
                             const AnalyzedAnimation& query,
                             const std::vector<AnalyzedAnimation>& corpus) {
  // The meshes are read again rather than kept from the analysis: only the shown few are needed.
  GALLOP_ASSIGN_OR_RETURN(const DeformingMesh query_mesh, ReadDeformingMesh(query.path));
  const size_t shown = std::min(report.results.size(), static_cast<size_t>(kMaxMatchPanels));
  std::vector<DeformingMesh> meshes;
  meshes.reserve(shown);
  MatchViewerPage page;
  page.title = absl::StrCat("gallop rank: ", query.path);
  page.query = {query.path, &query_mesh, ViewerKeyFrames(query.key_frames)};
  for (size_t i = 0; i < shown; ++i) {
    const RankResult& r = report.results[i];
    const auto entry = std::find_if(corpus.begin(), corpus.end(),
                                    [&](const AnalyzedAnimation& a) { return a.path == r.path; });
    GALLOP_ASSIGN_OR_RETURN(DeformingMesh mesh, ReadDeformingMesh(r.path));
    meshes.push_back(std::move(mesh));
    ViewerMatch m;
    m.rank = static_cast<int>(i) + 1;
    m.score = r.score;
    m.rho = r.rho;
    m.histogram_affinity = r.histogram_affinity;
    m.matched_frames = r.matched_frames;
    m.animation = {
        r.path, &meshes.back(),
        entry == corpus.end() ? std::vector<ViewerKeyFrame>{} : ViewerKeyFrames(entry->key_frames)};
    page.matches.push_back(std::move(m));
  }
  return WriteMatchViewer(dir, page);
}

absl::Status RunRank(const RankFlags& flags, std::ostream& out, std::ostream& log) {
  const auto start = Clock::now();
  GALLOP_ASSIGN_OR_RETURN(const MethodOptions method, ResolveMethod(flags.method));
  const bool log_stages = ShouldLogStages(flags.method);
  GALLOP_ASSIGN_OR_RETURN(const std::vector<std::string> paths, ExpandAnimationPaths(flags.corpus));
  std::optional<MotionModel> model;
  double model_ms = 0;
  if (!flags.model.empty()) {
    const auto model_start = Clock::now();
    GALLOP_ASSIGN_OR_RETURN(const std::string blob, ReadFileToString(flags.model));
    absl::StatusOr<MotionModel> read = MotionModel::Deserialize(blob);
    if (!read.ok()) {
      return Annotate(read.status(), flags.model);
    }
    model = *std::move(read);
    model_ms = MillisecondsSince(model_start);
  }
  // The viewer colours meshes by their key frames: keep them only when it is asked for.
  const bool keep_key_frames = !flags.html_out.empty();
  GALLOP_ASSIGN_OR_RETURN(const AnalyzedAnimation query,
                          ReadAndAnalyze(flags.query, flags.method.read, method.analysis, log,
                                         log_stages, keep_key_frames));
  std::vector<AnalyzedAnimation> corpus;
  double read_ms = query.read_ms, analysis_ms = query.analysis_ms;
  for (const std::string& path : paths) {
    GALLOP_ASSIGN_OR_RETURN(
        AnalyzedAnimation a,
        ReadAndAnalyze(path, flags.method.read, method.analysis, log, log_stages, keep_key_frames));
    read_ms += a.read_ms;
    analysis_ms += a.analysis_ms;
    corpus.push_back(std::move(a));
  }
  Timings timings = {{"read", read_ms}, {"analysis", analysis_ms}};
  if (model) {
    timings.emplace_back("read_model", model_ms);
  } else {
    const auto train_start = Clock::now();
    if (log_stages)
      log << "gallop: training on " << corpus.size() << " animations ..." << std::endl;
    absl::StatusOr<MotionModel> trained = TrainOnAnimations(corpus, method);
    if (!trained.ok()) return AsUsageError(trained.status());
    model = *std::move(trained);
    timings.emplace_back("train", MillisecondsSince(train_start));
  }
  const auto rank_start = Clock::now();
  RankReport report = RankCorpus(query, corpus, *model, method);
  timings.emplace_back("label_and_align", MillisecondsSince(rank_start));
  timings.emplace_back("total", MillisecondsSince(start));
  report.method = method.name;
  report.model = flags.model;
  report.timings_ms = std::move(timings);
  if (flags.top > 0 && static_cast<int>(report.results.size()) > flags.top) {
    report.results.resize(static_cast<size_t>(flags.top));
  }
  if (!flags.html_out.empty()) {
    GALLOP_RETURN_IF_ERROR(WriteRankViewer(flags.html_out, report, query, corpus));
  }
  if (flags.json) {
    out << RankToJson(report).dump(2) << "\n";
  } else {
    out << FormatRankText(report);
  }
  out.flush();
  return absl::OkStatus();
}

}  // namespace gallop::client
