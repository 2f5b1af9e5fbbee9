// The remote half of `gallop train`: gallopd trains a new model version on its whole stored
// corpus (rpc TrainModel), relabels every animation and switches to it; this shows the
// streamed progress and then describes the new model. The subcommand itself and its offline
// half (PATH... --out FILE) are client/train_command.h; main.cc asks ResolveRemoteTrain() which
// half runs.
#ifndef GALLOP_CLIENT_REMOTE_REMOTE_TRAIN_H_
#define GALLOP_CLIENT_REMOTE_REMOTE_TRAIN_H_

#include <cstdint>
#include <optional>
#include <ostream>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/remote/connection.h"

namespace CLI {
class App;
}  // namespace CLI

namespace gallop::client {

struct TrainFlags;  // client/train_command.h

struct RemoteTrainFlags {
  RemoteFlags remote;
  // TrainModelRequest fields; 0 / unset take the server method's values (48 clusters under
  // fused and graphs, 8 under thesis; 0.95 of the variance, 200 prototypes, seed 1234).
  int num_clusters = 0;
  std::optional<double> pca_variance;
  int max_prototypes = 0;
  std::optional<uint64_t> seed;
  // No progress display.
  bool quiet = false;
  // Print the new model as one JSON object instead of text.
  bool json = false;
};

// Registers the remote flags and the TrainModelRequest parameters (--clusters, --pca-variance,
// --max-prototypes, --seed) on the train subcommand `train_cmd` (made by AddTrainCommand), bound
// to `flags` (which must outlive parsing), and makes its PATH and --out optional: without PATH
// the server trains.
void AddRemoteTrainFlags(CLI::App* train_cmd, RemoteTrainFlags& flags);

// Whether the parsed `gallop train` runs on the server (no PATH given). When it does, takes
// --json and --quiet from `offline`. Usage errors: PATH without --out; --out, or the method
// flags, without PATH; the server's parameters or --server with PATH.
absl::StatusOr<bool> ResolveRemoteTrain(const TrainFlags& offline, RemoteTrainFlags& flags);

// Runs the parsed `gallop train`: RunRemoteTrain() when ResolveRemoteTrain() says the server
// trains, RunTrain() (offline, `err` receiving its stage log) otherwise.
absl::Status RunTrainOfflineOrRemote(const TrainFlags& offline, RemoteTrainFlags& flags,
                                     std::ostream& out, std::ostream& err);

// Runs the training, progress on `err` (a redrawn bar on a terminal, one line per stage
// otherwise), the new model's description on `out`. No deadline unless --timeout: training a
// large corpus takes as long as it takes. Errors as FromGrpcStatus(): FAILED_PRECONDITION for
// a corpus too small, ABORTED when a training is already running.
absl::Status RunRemoteTrain(const RemoteTrainFlags& flags, std::ostream& out, std::ostream& err);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_REMOTE_TRAIN_H_
