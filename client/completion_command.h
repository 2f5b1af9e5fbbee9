// `gallop completion bash`: prints a bash completion script for gallop and gallopd, made from
// the command line's own definition, so it lists exactly the subcommands and flags gallop has.
// gallop's subcommands and each one's flags are written into the script; gallopd's flags are
// read from `gallopd --help` when completing. Source it (`source <(gallop completion bash)`)
// or install it as /usr/share/bash-completion/completions/{gallop,gallopd}, as the package does.
#ifndef GALLOP_CLIENT_COMPLETION_COMMAND_H_
#define GALLOP_CLIENT_COMPLETION_COMMAND_H_

#include <CLI/CLI.hpp>
#include <ostream>
#include <string>

namespace gallop::client {

struct CompletionFlags {
  std::string shell = "bash";
};

CLI::App* AddCompletionCommand(CLI::App& app, CompletionFlags& flags);

// Writes the script for `root` (gallop's whole command line) to `out`.
void WriteBashCompletion(const CLI::App& root, std::ostream& out);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_COMPLETION_COMMAND_H_
