// The subcommands of `gallop` that only talk to gallopd (ingest, query, list, show, update,
// delete, export, health), registered and dispatched together so main.cc needs two calls. The
// remote halves of the shared subcommands compare and train are remote_compare.h and
// remote_train.h.
#ifndef GALLOP_CLIENT_REMOTE_REMOTE_COMMANDS_H_
#define GALLOP_CLIENT_REMOTE_REMOTE_COMMANDS_H_

#include <CLI/App.hpp>
#include <optional>
#include <ostream>

#include "absl/status/status.h"
#include "client/remote/animation_commands.h"
#include "client/remote/health_command.h"
#include "client/remote/ingest_command.h"
#include "client/remote/query_command.h"

namespace gallop::client {

struct RemoteCommands {
  IngestFlags ingest;
  QueryFlags query;
  ListFlags list;
  ShowFlags show;
  UpdateFlags update;
  DeleteFlags remove;
  ExportFlags exporter;
  HealthFlags health;
  CLI::App* ingest_cmd = nullptr;
  CLI::App* query_cmd = nullptr;
  CLI::App* list_cmd = nullptr;
  CLI::App* show_cmd = nullptr;
  CLI::App* update_cmd = nullptr;
  CLI::App* delete_cmd = nullptr;
  CLI::App* export_cmd = nullptr;
  CLI::App* health_cmd = nullptr;
};

// Registers every subcommand of RemoteCommands on `app`; `commands` must outlive parsing.
void AddRemoteCommands(CLI::App& app, RemoteCommands& commands);

// After parsing: the status of the remote subcommand that was parsed (output to `out`,
// progress to `err`), or nullopt when none of them was.
std::optional<absl::Status> RunParsedRemoteCommand(const RemoteCommands& commands,
                                                   std::ostream& out, std::ostream& err);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_REMOTE_COMMANDS_H_
