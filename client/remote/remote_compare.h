// The remote half of `gallop compare`: similarity of two stored animations computed by gallopd
// (rpc Compare) with Smith-Waterman under the active model, DTW or mDTW. main.cc decides
// between this and the offline comparison of two files (client/compare_command.h).
#ifndef GALLOP_CLIENT_REMOTE_REMOTE_COMPARE_H_
#define GALLOP_CLIENT_REMOTE_REMOTE_COMPARE_H_

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/remote/connection.h"
#include "gallop/v1/gallop.pb.h"

namespace gallop::client {

struct RemoteCompareFlags {
  RemoteFlags remote;
  // Stored animation ids, > 0.
  int64_t first_id = 0;
  int64_t second_id = 0;
  v1::Aligner aligner = v1::ALIGNER_SMITH_WATERMAN;
  // One JSON object: first_id, second_id, aligner ("sw", "dtw", "mdtw"), rho, delta_ab,
  // delta_aa, delta_bb, distance, model_version, matched_frames (proto_json.h).
  bool json = false;
};

// The id `text` stands for when it is a positive decimal integer that is not also an existing
// path (a file called "12" is compared offline); nullopt otherwise.
std::optional<int64_t> ParseRemoteId(const std::string& text);

// Maps "sw", "dtw", "mdtw" (any case; "" = "sw") to the aligner; nullopt for anything else.
std::optional<v1::Aligner> ParseAligner(const std::string& name);

// Compares the two ids on the server and prints rho with its deltas (or the DTW distance) and
// the aligned frame ranges, or the JSON object, to `out`. NOT_FOUND for an unknown id,
// FAILED_PRECONDITION for Smith-Waterman before any model exists (FromGrpcStatus messages).
absl::Status RunRemoteCompare(const RemoteCompareFlags& flags, std::ostream& out);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_REMOTE_COMPARE_H_
