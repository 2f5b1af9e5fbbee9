// `gallop query PATH | --id ID`: ranks the animations stored in gallopd by how much they move
// like a target (rpc Query) and prints them best first, as a table or as JSON.
#ifndef GALLOP_CLIENT_REMOTE_QUERY_COMMAND_H_
#define GALLOP_CLIENT_REMOTE_QUERY_COMMAND_H_

#include <CLI/App.hpp>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/remote/connection.h"
#include "client/remote/upload.h"
#include "gallop/v1/gallop.pb.h"

namespace gallop::client {

struct QueryFlags {
  RemoteFlags remote;
  UploadFlags upload;
  // Exactly one of: an animation to upload (analysed by the server, not stored) ...
  std::string path;
  // ... or a stored animation's id (> 0).
  int64_t id = 0;
  // Results wanted, in [1, 1000].
  int top_k = 10;
  // Only results with rho >= min_rho, in [0, 1] (Smith-Waterman only).
  std::optional<double> min_rho;
  // Only animations carrying every one of these tags.
  std::vector<std::string> tags;
  v1::Aligner aligner = v1::ALIGNER_SMITH_WATERMAN;
  // With --id: leave the target itself out of the results.
  bool exclude_self = false;
  // {"results": [...]} (proto_json.h QueryResultToJson per result, best first) plus the
  // query's model_version, candidates and aligner.
  bool json = false;
  // Folder to write the match viewer into (query_viewer.h); empty = none.
  std::string html_out;
};

// Registers the subcommand on `app`, bound to `flags` (which must outlive parsing).
CLI::App* AddQueryCommand(CLI::App& app, QueryFlags& flags);

// Runs the query; the table or JSON goes to `out`, upload progress to `err`. Usage error
// unless exactly one of PATH and --id is given; errors of reading PATH name it; server errors
// as FromGrpcStatus() (NOT_FOUND for an unknown id, FAILED_PRECONDITION before any model).
absl::Status RunQuery(const QueryFlags& flags, std::ostream& out, std::ostream& err);

// The ranked table: rank, id, name, rho (or distance for DTW/MDTW), the query's and the
// result's aligned frame spans and the number of aligned key-frame pairs.
std::string FormatQueryTable(const v1::QueryResponse& response);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_QUERY_COMMAND_H_
