// The remote half of `gallop compare`: similarity of two stored animations computed by gallopd
// (rpc Compare) with Smith-Waterman under the active model, DTW or mDTW. The subcommand itself
// and its offline half (two files) are client/compare_command.h; main.cc asks
// ResolveRemoteCompare() which half runs.
#ifndef GALLOP_CLIENT_REMOTE_REMOTE_COMPARE_H_
#define GALLOP_CLIENT_REMOTE_REMOTE_COMPARE_H_

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/remote/connection.h"
#include "gallop/v1/gallop.pb.h"

namespace CLI {
class App;
}  // namespace CLI

namespace gallop::client {

struct CompareFlags;  // client/compare_command.h

struct RemoteCompareFlags {
  RemoteFlags remote;
  // Stored animation ids, > 0.
  int64_t first_id = 0;
  int64_t second_id = 0;
  v1::Aligner aligner = v1::ALIGNER_SMITH_WATERMAN;
  // One JSON object shaped like the offline compare's: a, b (the ids), mode ("server"),
  // aligner, model_version, rho, delta_ab, delta_aa, delta_bb, dtw_distance (DTW/mDTW only),
  // matched_frames [{a: {first, last}, b: {first, last}, a_key_frame, b_key_frame}].
  bool json = false;
};

// Registers --server, --tls, --tls-ca and --timeout on the compare subcommand `compare_cmd`
// (made by AddCompareCommand), bound to `flags` (which must outlive parsing).
void AddRemoteCompareFlags(CLI::App* compare_cmd, RemoteCompareFlags& flags);

// Whether the parsed `gallop compare A B` runs on the server: when --server was given, or when
// both A and B are ids (ParseRemoteId). When it does, fills flags' ids, aligner and json from
// `offline`. Usage errors: --server with an argument that is not an id; offline-only flags
// (--model, --png-out, --method, --method-option) with a remote comparison.
absl::StatusOr<bool> ResolveRemoteCompare(const CompareFlags& offline, RemoteCompareFlags& flags);

// Runs the parsed `gallop compare`: RunRemoteCompare() when ResolveRemoteCompare() says the
// server compares, RunCompare() (offline, `log` receiving its stage log) otherwise.
absl::Status RunCompareOfflineOrRemote(const CompareFlags& offline, RemoteCompareFlags& flags,
                                       std::ostream& out, std::ostream& log);

// The id `text` stands for when it is a positive decimal integer that is not also an existing
// path (a file called "12" is compared offline); nullopt otherwise.
std::optional<int64_t> ParseRemoteId(const std::string& text);

// Compares the two ids on the server and prints rho with its deltas (or the DTW distance) and
// the aligned key frames with their frame ranges, or the JSON object, to `out`. NOT_FOUND for an
// unknown id, FAILED_PRECONDITION for Smith-Waterman before any model exists (FromGrpcStatus).
absl::Status RunRemoteCompare(const RemoteCompareFlags& flags, std::ostream& out);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_REMOTE_COMPARE_H_
