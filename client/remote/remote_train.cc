#include "client/remote/remote_train.h"

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/command_status.h"
#include "client/remote/progress.h"
#include "client/remote/proto_json.h"
#include "client/train_command.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::client {
namespace {

// "embedding" for STAGE_EMBEDDING.
std::string StageName(v1::TrainModelProgress::Stage stage) {
  std::string name = v1::TrainModelProgress::Stage_Name(stage);
  if (absl::StartsWith(name, "STAGE_")) name = name.substr(6);
  return absl::AsciiStrToLower(name);
}

nlohmann::ordered_json ModelToJson(const v1::Model& m) {
  nlohmann::ordered_json clusters = nlohmann::ordered_json::array();
  for (const v1::Cluster& c : m.clusters()) {
    clusters.push_back({{"label", c.label()}, {"graph_count", c.graph_count()}});
  }
  return nlohmann::ordered_json{{"version", m.version()},
                                {"trained_at", FormatTimestamp(m.trained_at())},
                                {"trained_on_animations", m.trained_on_animations()},
                                {"trained_on_graphs", m.trained_on_graphs()},
                                {"num_clusters", m.num_clusters()},
                                {"clusters", std::move(clusters)},
                                {"num_prototypes", m.num_prototypes()},
                                {"pca_components", m.pca_components()},
                                {"pca_variance", m.pca_variance()},
                                {"seed", m.seed()},
                                {"gap_cost", m.gap_cost()},
                                {"corpus_animations", m.corpus_animations()}};
}

void PrintModel(const v1::Model& m, std::ostream& out) {
  out << absl::StrFormat(
      "model version %d: %d clusters from %d distinct key-frame graphs of %d animations\n",
      m.version(), m.num_clusters(), m.trained_on_graphs(), m.trained_on_animations());
  out << absl::StrFormat(
      "  %d prototypes, %d principal components (%.3g of the variance), seed %d, gap cost "
      "%.4g\n",
      m.num_prototypes(), m.pca_components(), m.pca_variance(), m.seed(), m.gap_cost());
  std::vector<std::string> sizes;
  for (const v1::Cluster& c : m.clusters()) {
    sizes.push_back(absl::StrCat(c.label(), ":", c.graph_count()));
  }
  out << "  graphs per cluster (label:count) " << absl::StrJoin(sizes, " ") << "\n";
  out << absl::StrFormat("  trained %s; %d animations stored now\n",
                         FormatTimestamp(m.trained_at()), m.corpus_animations());
}

}  // namespace

void AddRemoteTrainFlags(CLI::App* train_cmd, RemoteTrainFlags& flags) {
  for (const char* name : {"paths", "--out"}) {
    if (CLI::Option* option = train_cmd->get_option_no_throw(name)) option->required(false);
  }
  train_cmd
      ->add_option("--clusters", flags.num_clusters,
                   "Server training: clusters K, in [2, 64] (0: the server method's)")
      ->check(CLI::Range(0, 64))
      ->type_name("K");
  train_cmd
      ->add_option_function<double>(
          "--pca-variance", [&flags](const double& v) { flags.pca_variance = v; },
          "Server training: fraction of the embedding variance kept, in (0, 1] (default: the "
          "server method's)")
      ->check(CLI::Range(0.0, 1.0))
      ->type_name("F");
  train_cmd
      ->add_option("--max-prototypes", flags.max_prototypes,
                   "Server training: prototype graphs, in [1, 4096] (0: the server method's)")
      ->check(CLI::Range(0, 4096))
      ->type_name("N");
  train_cmd
      ->add_option_function<uint64_t>(
          "--seed", [&flags](const uint64_t& v) { flags.seed = v; },
          "Server training: seed of k-means++ and the prototypes (default: the server method's)")
      ->type_name("S");
  AddRemoteFlags(train_cmd, flags.remote);
  train_cmd->footer(
      "Without PATH, gallopd trains a new model version on its whole stored corpus (--server, "
      "--clusters, --pca-variance, --max-prototypes, --seed) and switches to it.");
}

absl::StatusOr<bool> ResolveRemoteTrain(const TrainFlags& offline, RemoteTrainFlags& flags) {
  if (offline.inputs.empty()) {
    if (!offline.out.empty() || offline.method.method != "default" ||
        !offline.method.method_options.empty()) {
      return UsageError(
          "train: --out, --method and --method-option need PATH... (training on files); "
          "without PATH the server trains on its corpus");
    }
    flags.json = offline.json;
    flags.quiet = offline.method.quiet;
    return true;
  }
  if (offline.out.empty()) return UsageError("train: --out FILE is required with PATH...");
  if (!flags.remote.server.empty() || flags.num_clusters != 0 || flags.pca_variance ||
      flags.max_prototypes != 0 || flags.seed) {
    return UsageError(
        "train: --server, --clusters, --pca-variance, --max-prototypes and --seed are for the "
        "server's training (no PATH); offline, set the model with --method-option");
  }
  return false;
}

absl::Status RunTrainOfflineOrRemote(const TrainFlags& offline, RemoteTrainFlags& flags,
                                     std::ostream& out, std::ostream& err) {
  absl::StatusOr<bool> remote = ResolveRemoteTrain(offline, flags);
  if (!remote.ok()) return remote.status();
  return *remote ? RunRemoteTrain(flags, out, err) : RunTrain(offline, out, err);
}

absl::Status RunRemoteTrain(const RemoteTrainFlags& flags, std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = OpenChannel(flags.remote);
  if (!channel.ok()) return channel.status();
  std::unique_ptr<v1::Motion::Stub> stub = v1::Motion::NewStub(*channel);
  grpc::ClientContext context;
  SetDeadline(context, flags.remote, 0);
  v1::TrainModelRequest request;
  request.set_num_clusters(flags.num_clusters);
  if (flags.pca_variance) request.set_pca_variance(*flags.pca_variance);
  request.set_max_prototypes(flags.max_prototypes);
  if (flags.seed) request.set_seed(*flags.seed);

  std::unique_ptr<grpc::ClientReader<v1::TrainModelProgress>> reader =
      stub->TrainModel(&context, request);
  ProgressLine progress(err, StderrIsInteractive(flags.quiet));
  const bool notes = !flags.quiet && !progress.interactive();
  v1::TrainModelProgress message;
  std::optional<v1::Model> model;
  v1::TrainModelProgress::Stage last_stage = v1::TrainModelProgress::STAGE_UNSPECIFIED;
  while (reader->Read(&message)) {
    if (message.has_model()) model = message.model();
    const std::string stage = StageName(message.stage());
    progress.Update("train", message.fraction(),
                    message.message().empty() ? stage : message.message());
    if (notes && message.stage() != last_stage) {
      progress.Note(absl::StrFormat("gallop: train: %3.0f%% %s%s", 100 * message.fraction(), stage,
                                    message.message().empty() ? "" : ": " + message.message()));
    }
    last_stage = message.stage();
  }
  const grpc::Status status = reader->Finish();
  progress.Clear();
  if (!status.ok()) return FromGrpcStatus(status, flags.remote, "train");
  if (!model) {
    return absl::InternalError("train: the server ended the stream without the new model");
  }
  if (flags.json) {
    out << ModelToJson(*model).dump(2) << "\n";
  } else {
    PrintModel(*model, out);
  }
  out.flush();
  return absl::OkStatus();
}

}  // namespace gallop::client
