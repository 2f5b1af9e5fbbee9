#include "client/remote/remote_train.h"

#include <grpcpp/grpcpp.h>

#include <nlohmann/json.hpp>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/remote/progress.h"
#include "client/remote/proto_json.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::client {
namespace {

// "embedding" for STAGE_EMBEDDING.
std::string StageName(v1::TrainModelProgress::Stage stage) {
  std::string name = v1::TrainModelProgress::Stage_Name(stage);
  if (absl::StartsWith(name, "STAGE_")) name = name.substr(6);
  return absl::AsciiStrToLower(name);
}

nlohmann::json ModelToJson(const v1::Model& m) {
  nlohmann::json clusters = nlohmann::json::array();
  for (const v1::Cluster& c : m.clusters()) {
    clusters.push_back({{"label", c.label()}, {"graph_count", c.graph_count()}});
  }
  return nlohmann::json{{"version", m.version()},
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
