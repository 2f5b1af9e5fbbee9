// `gallop ingest PATH...`: uploads animations to gallopd (rpc Ingest), one stream per PATH, and
// prints each one's id and what the server's analysis found.
#ifndef GALLOP_CLIENT_REMOTE_INGEST_COMMAND_H_
#define GALLOP_CLIENT_REMOTE_INGEST_COMMAND_H_

#include <CLI/App.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/remote/connection.h"
#include "client/remote/upload.h"

namespace gallop::client {

struct IngestFlags {
  RemoteFlags remote;
  UploadFlags upload;
  // Each PATH is one animation: a folder of .obj or .drc frames, or an .obj/.pc2 pair.
  std::vector<std::string> paths;
  // Display name; only with one PATH (default: the file's stem or the folder's name).
  std::string name;
  // Tags given to every uploaded animation.
  std::vector<std::string> tags;
  // Print one JSON document at the end instead of a line per file.
  bool json = false;
};

// Registers the subcommand on `app`, bound to `flags` (which must outlive parsing).
CLI::App* AddIngestCommand(CLI::App& app, IngestFlags& flags);

// Uploads every path in order: result lines (or the JSON document) go to `out`, progress and
// per-file errors to `err`. A file that fails (unreadable, or refused by the server) does not
// stop the others (its error goes to `err`), except when the server is unreachable. Returns OK when
// every file was stored (or already was); otherwise an error naming the files that failed (the
// first one's code). Usage error for --name with several paths.
absl::Status RunIngest(const IngestFlags& flags, std::ostream& out, std::ostream& err);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_INGEST_COMMAND_H_
