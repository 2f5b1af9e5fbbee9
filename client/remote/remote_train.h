// The remote half of `gallop train`: gallopd trains a new model version on its whole stored
// corpus (rpc TrainModel), relabels every animation and switches to it; this shows the
// streamed progress and then describes the new model. main.cc decides between this and
// training offline on files (client/train_command.h).
#ifndef GALLOP_CLIENT_REMOTE_REMOTE_TRAIN_H_
#define GALLOP_CLIENT_REMOTE_REMOTE_TRAIN_H_

#include <cstdint>
#include <optional>
#include <ostream>

#include "absl/status/status.h"
#include "client/remote/connection.h"

namespace gallop::client {

struct RemoteTrainFlags {
  RemoteFlags remote;
  // TrainModelRequest fields; 0 / unset take the server's defaults (8 clusters, 0.95 of the
  // variance, 256 prototypes, seed 1234).
  int num_clusters = 0;
  std::optional<double> pca_variance;
  int max_prototypes = 0;
  std::optional<uint64_t> seed;
  // No progress display.
  bool quiet = false;
  // Print the new model as one JSON object instead of text.
  bool json = false;
};

// Runs the training, progress on `err` (a redrawn bar on a terminal, one line per stage
// otherwise), the new model's description on `out`. No deadline unless --timeout: training a
// large corpus takes as long as it takes. Errors as FromGrpcStatus(): FAILED_PRECONDITION for
// a corpus too small, ABORTED when a training is already running.
absl::Status RunRemoteTrain(const RemoteTrainFlags& flags, std::ostream& out, std::ostream& err);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_REMOTE_TRAIN_H_
