// `gallop`: the command line. Subcommands live one per file (analyze_command.h,
// synth_command.h); this file only wires them to CLI11 and maps their status to an exit code.
#include <CLI/CLI.hpp>
#include <iostream>

#include "client/analyze_command.h"
#include "client/command_status.h"
#include "client/remote/remote_commands.h"
#include "client/synth_command.h"

int main(int argc, char** argv) {
  CLI::App app{"Gallop: finds deforming-mesh animations that move alike.", "gallop"};
  app.require_subcommand(1);
  gallop::client::AnalyzeFlags analyze_flags;
  gallop::client::SynthFlags synth_flags;
  CLI::App* analyze = gallop::client::AddAnalyzeCommand(app, analyze_flags);
  CLI::App* synth = gallop::client::AddSynthCommand(app, synth_flags);
  gallop::client::RemoteCommands remote;
  gallop::client::AddRemoteCommands(app, remote);

  // CLI11 reports parse errors by exception; they stop here and become exit code 2.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : gallop::client::kExitUsageError;
  }

  absl::Status status;
  if (analyze->parsed()) {
    status = gallop::client::RunAnalyze(analyze_flags, std::cout, std::cerr,
                                        gallop::client::ShouldLogStages(analyze_flags));
  } else if (synth->parsed()) {
    status = gallop::client::RunSynth(synth_flags, std::cout);
  } else if (auto remote_status =
                 gallop::client::RunParsedRemoteCommand(remote, std::cout, std::cerr)) {
    status = *std::move(remote_status);
  }
  if (!status.ok()) std::cerr << "gallop: error: " << status.message() << std::endl;
  return gallop::client::ExitCodeFor(status);
}
