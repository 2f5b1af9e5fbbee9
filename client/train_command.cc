#include "client/train_command.h"

#include <CLI/CLI.hpp>
#include <chrono>
#include <nlohmann/json.hpp>
#include <utility>

#include "absl/strings/str_cat.h"
#include "client/command_status.h"
#include "core/io/file_util.h"
#include "core/status_macros.h"
#include "core/timing.h"

namespace gallop::client {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

CLI::App* AddTrainCommand(CLI::App& app, TrainFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "train", "Fit the cluster model on the key-frame graphs of a corpus and write it to a file");
  cmd->add_option("paths", flags.inputs,
                  "Animations; a folder holding .pc2 files stands for each .obj + .pc2 pair in it")
      ->required()
      ->type_name("PATH");
  cmd->add_option("--out", flags.out, "Model file to write (for compare/rank --model)")
      ->required()
      ->type_name("FILE");
  cmd->add_flag("--json", flags.json, "Print one JSON document instead of the text summary");
  AddMethodFlags(cmd, flags.method);
  return cmd;
}

absl::StatusOr<MotionModel> TrainOnAnimations(const std::vector<AnalyzedAnimation>& corpus,
                                              const MethodOptions& method) {
  std::vector<Graph> graphs;
  std::vector<Eigen::MatrixXd> histograms;
  for (const AnalyzedAnimation& a : corpus) {
    graphs.insert(graphs.end(), a.graphs.begin(), a.graphs.end());
    if (method.model.frame_codes > 0) histograms.push_back(a.histograms);
  }
  GedCache cache(method.model.ged);
  return MotionModel::Train(graphs, histograms, method.model, &cache);
}

absl::Status RunTrain(const TrainFlags& flags, std::ostream& out, std::ostream& log) {
  const auto start = Clock::now();
  GALLOP_ASSIGN_OR_RETURN(const MethodOptions method, ResolveMethod(flags.method));
  if (flags.out.empty()) return UsageError("train: --out is empty");
  const bool log_stages = ShouldLogStages(flags.method);
  GALLOP_ASSIGN_OR_RETURN(const std::vector<std::string> paths, ExpandAnimationPaths(flags.inputs));
  TrainReport report;
  report.method = method.name;
  report.out = flags.out;
  std::vector<AnalyzedAnimation> corpus;
  double read_ms = 0, analysis_ms = 0;
  for (const std::string& path : paths) {
    GALLOP_ASSIGN_OR_RETURN(AnalyzedAnimation a, ReadAndAnalyze(path, flags.method.read,
                                                                method.analysis, log, log_stages));
    read_ms += a.read_ms;
    analysis_ms += a.analysis_ms;
    report.inputs.push_back(a.path);
    report.key_frames.push_back(static_cast<int>(a.graphs.size()));
    corpus.push_back(std::move(a));
  }
  auto train_start = Clock::now();
  if (log_stages) log << "gallop: training on " << corpus.size() << " animations ..." << std::endl;
  absl::StatusOr<MotionModel> model = TrainOnAnimations(corpus, method);
  if (!model.ok()) return AsUsageError(model.status());
  const double train_ms = MillisecondsSince(train_start);
  const std::string blob = model->Serialize();
  auto write_start = Clock::now();
  GALLOP_RETURN_IF_ERROR(WriteStringToFile(flags.out, blob));
  report.bytes = static_cast<int64_t>(blob.size());
  report.stats = model->stats();
  report.timings_ms = {{"read", read_ms},
                       {"analysis", analysis_ms},
                       {"train", train_ms},
                       {"write", MillisecondsSince(write_start)},
                       {"total", MillisecondsSince(start)}};
  if (flags.json) {
    out << TrainToJson(report).dump(2) << "\n";
  } else {
    out << FormatTrainText(report);
  }
  out.flush();
  return absl::OkStatus();
}

}  // namespace gallop::client
