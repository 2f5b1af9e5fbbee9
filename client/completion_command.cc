#include "client/completion_command.h"

#include <string>
#include <vector>

#include "absl/strings/str_join.h"

namespace gallop::client {
namespace {

// The flags of `app` as typed: --long for each long name, -s for each short one.
std::vector<std::string> FlagsOf(const CLI::App& app) {
  std::vector<std::string> flags;
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& name : option->get_lnames()) flags.push_back("--" + name);
    for (const std::string& name : option->get_snames()) flags.push_back("-" + name);
  }
  return flags;
}

}  // namespace

CLI::App* AddCompletionCommand(CLI::App& app, CompletionFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "completion", "Print a bash completion script for gallop and gallopd (source it)");
  cmd->add_option("shell", flags.shell, "Shell to complete in (bash)")
      ->check(CLI::IsMember({"bash"}))
      ->capture_default_str();
  return cmd;
}

void WriteBashCompletion(const CLI::App& root, std::ostream& out) {
  std::vector<std::string> names;
  std::string cases;
  for (const CLI::App* sub : root.get_subcommands({})) {
    names.push_back(sub->get_name());
    cases +=
        "    " + sub->get_name() + ") words=\"" + absl::StrJoin(FlagsOf(*sub), " ") + "\" ;;\n";
  }
  std::vector<std::string> top = names;
  for (const std::string& flag : FlagsOf(root)) top.push_back(flag);
  out << "# bash completion for gallop and gallopd: `source <(gallop completion bash)`.\n"
         "_gallop() {\n"
         "  local cur=${COMP_WORDS[COMP_CWORD]} sub=\"\" w words\n"
         "  for w in \"${COMP_WORDS[@]:1:COMP_CWORD-1}\"; do\n"
         "    case $w in\n"
         "      "
      << absl::StrJoin(names, "|")
      << ") sub=$w; break ;;\n"
         "    esac\n"
         "  done\n"
         "  case $sub in\n"
      << cases << "    *) words=\"" << absl::StrJoin(top, " ")
      << "\" ;;\n"
         "  esac\n"
         "  if [[ -z $sub || $cur == -* ]]; then\n"
         "    COMPREPLY=($(compgen -W \"$words\" -- \"$cur\"))\n"
         "  else\n"
         "    COMPREPLY=($(compgen -f -- \"$cur\"))\n"
         "  fi\n"
         "}\n"
         "_gallopd() {\n"
         "  local cur=${COMP_WORDS[COMP_CWORD]}\n"
         "  if [[ $cur == -* ]]; then\n"
         "    COMPREPLY=($(compgen -W \"$(\"${COMP_WORDS[0]}\" --help 2>/dev/null |"
         " grep -o -- '--[a-z0-9-]*' | sort -u)\" -- \"$cur\"))\n"
         "  else\n"
         "    COMPREPLY=($(compgen -f -- \"$cur\"))\n"
         "  fi\n"
         "}\n"
         "complete -o filenames -F _gallop gallop\n"
         "complete -o filenames -F _gallopd gallopd\n";
}

}  // namespace gallop::client
