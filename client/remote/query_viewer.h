// `gallop query --html-out DIR`: the match viewer (client/match_viewer.h) of a remote query.
// Every shown animation stored on the server comes back through the rpcs `gallop export` and
// `gallop show` use: its frames by ExportAnimation (decoded here), its key frames' segmentation
// by GetAnalysis with node_of_triangle. An uploaded query is not stored and its analysis is not
// returned, so its panel shows its frames in grey.
#ifndef GALLOP_CLIENT_REMOTE_QUERY_VIEWER_H_
#define GALLOP_CLIENT_REMOTE_QUERY_VIEWER_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/match_viewer.h"
#include "client/remote/connection.h"
#include "client/remote/upload.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::client {

// The key frames of `analysis` (fetched with include_node_of_triangle) with KeyFrameFaceColors.
// INVALID_ARGUMENT naming `name` and the key frame when its frames lie outside [0, frames) or its
// node_of_triangle does not hold `triangles` entries.
absl::StatusOr<std::vector<ViewerKeyFrame>> ViewerKeyFramesFromProto(const v1::Analysis& analysis,
                                                                     const std::string& name,
                                                                     int frames, int triangles);

// Writes the viewer of `response` into `dir`: the query (stored animation `query_id`, or
// `upload` when the query was uploaded) and the first kMaxMatchPanels results. Errors: the
// rpcs' (FromGrpcStatus), the frames' decoding errors naming the animation, and
// WriteMatchViewer's.
absl::Status WriteQueryViewer(const std::filesystem::path& dir, v1::Motion::Stub& stub,
                              const RemoteFlags& remote, const v1::QueryResponse& response,
                              int64_t query_id, const UploadSource* upload);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_QUERY_VIEWER_H_
