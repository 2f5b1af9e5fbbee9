// `gallop`: the command line. Subcommands live one per file (analyze_command.h,
// synth_command.h, compare_command.h, train_command.h, rank_command.h); this file only wires them
// to CLI11 and maps their status to an exit code.
#include <CLI/CLI.hpp>
#include <iostream>

#include "client/analyze_command.h"
#include "client/command_status.h"
#include "client/compare_command.h"
#include "client/completion_command.h"
#include "client/rank_command.h"
#include "client/remote/remote_commands.h"
#include "client/remote/remote_compare.h"
#include "client/remote/remote_train.h"
#include "client/synth_command.h"
#include "client/train_command.h"
#include "core/openmp_wait_policy.h"

int main(int argc, char** argv) {
  CLI::App app{"Gallop: finds deforming-mesh animations that move alike.", "gallop"};
  app.set_version_flag("--version", "gallop " GALLOP_VERSION);
  app.require_subcommand(1);
  gallop::client::AnalyzeFlags analyze_flags;
  gallop::client::SynthFlags synth_flags;
  CLI::App* analyze = gallop::client::AddAnalyzeCommand(app, analyze_flags);
  CLI::App* synth = gallop::client::AddSynthCommand(app, synth_flags);
  gallop::client::CompareFlags compare_flags;
  gallop::client::TrainFlags train_flags;
  gallop::client::RankFlags rank_flags;
  CLI::App* compare = gallop::client::AddCompareCommand(app, compare_flags);
  CLI::App* train = gallop::client::AddTrainCommand(app, train_flags);
  gallop::client::RemoteCompareFlags remote_compare_flags;
  gallop::client::RemoteTrainFlags remote_train_flags;
  gallop::client::AddRemoteCompareFlags(compare, remote_compare_flags);
  gallop::client::AddRemoteTrainFlags(train, remote_train_flags);
  CLI::App* rank = gallop::client::AddRankCommand(app, rank_flags);
  gallop::client::RemoteCommands remote;
  gallop::client::AddRemoteCommands(app, remote);
  gallop::client::CompletionFlags completion_flags;
  CLI::App* completion = gallop::client::AddCompletionCommand(app, completion_flags);

  // CLI11 reports parse errors by exception; they stop here and become exit code 2.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : gallop::client::kExitUsageError;
  }

  // The commands that may analyse meshes in this process re-execute with a passive OpenMP wait
  // (core/openmp_wait_policy.h); the others would only pay for a second start-up.
  if (analyze->parsed() || synth->parsed() || compare->parsed() || train->parsed() ||
      rank->parsed()) {
    gallop::UsePassiveOpenMpWaitPolicy(argv);
  }
  absl::Status status;
  if (completion->parsed()) {
    gallop::client::WriteBashCompletion(app, std::cout);
    return 0;
  }
  if (analyze->parsed()) {
    status = gallop::client::RunAnalyze(analyze_flags, std::cout, std::cerr,
                                        gallop::client::ShouldLogStages(analyze_flags));
  } else if (synth->parsed()) {
    status = gallop::client::RunSynth(synth_flags, std::cout);
  } else if (compare->parsed()) {
    status = gallop::client::RunCompareOfflineOrRemote(compare_flags, remote_compare_flags,
                                                       std::cout, std::cerr);
  } else if (train->parsed()) {
    status = gallop::client::RunTrainOfflineOrRemote(train_flags, remote_train_flags, std::cout,
                                                     std::cerr);
  } else if (rank->parsed()) {
    status = gallop::client::RunRank(rank_flags, std::cout, std::cerr);
  } else if (auto remote_status =
                 gallop::client::RunParsedRemoteCommand(remote, std::cout, std::cerr)) {
    status = *std::move(remote_status);
  }
  if (!status.ok()) std::cerr << "gallop: error: " << status.message() << std::endl;
  return gallop::client::ExitCodeFor(status);
}
