// Parsing a command line in-process, for the tests of flag sets (CLI11).
#ifndef GALLOP_TESTS_CLI_PARSE_H_
#define GALLOP_TESTS_CLI_PARSE_H_

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace gallop::testing {

// Parses `args` (the program's name first) with `app`; INVALID_ARGUMENT with CLI11's message
// when it refuses them.
inline absl::Status ParseCommandLine(CLI::App& app, const std::vector<std::string>& args) {
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return absl::InvalidArgumentError(e.what());
  }
  return absl::OkStatus();
}

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_CLI_PARSE_H_
