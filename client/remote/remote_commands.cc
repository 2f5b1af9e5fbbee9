#include "client/remote/remote_commands.h"

namespace gallop::client {

void AddRemoteCommands(CLI::App& app, RemoteCommands& c) {
  c.ingest_cmd = AddIngestCommand(app, c.ingest);
  c.query_cmd = AddQueryCommand(app, c.query);
  c.list_cmd = AddListCommand(app, c.list);
  c.show_cmd = AddShowCommand(app, c.show);
  c.update_cmd = AddUpdateCommand(app, c.update);
  c.delete_cmd = AddDeleteCommand(app, c.remove);
  c.export_cmd = AddExportCommand(app, c.exporter);
  c.health_cmd = AddHealthCommand(app, c.health);
}

std::optional<absl::Status> RunParsedRemoteCommand(const RemoteCommands& c, std::ostream& out,
                                                   std::ostream& err) {
  if (c.ingest_cmd->parsed()) return RunIngest(c.ingest, out, err);
  if (c.query_cmd->parsed()) return RunQuery(c.query, out, err);
  if (c.list_cmd->parsed()) return RunList(c.list, out);
  if (c.show_cmd->parsed()) return RunShow(c.show, out);
  if (c.update_cmd->parsed()) return RunUpdate(c.update, out);
  if (c.delete_cmd->parsed()) return RunDelete(c.remove, out);
  if (c.export_cmd->parsed()) return RunExport(c.exporter, out, err);
  if (c.health_cmd->parsed()) return RunHealth(c.health, out);
  return std::nullopt;
}

}  // namespace gallop::client
