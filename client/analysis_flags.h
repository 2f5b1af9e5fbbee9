// The analysis option flags (docs/method.md#parameters and the extensions of AnalysisOptions) that
// every command analysing animations takes: one per entry of the option table
// (core/option_table.h) that names a flag, with its help, range and names from the table.
#ifndef GALLOP_CLIENT_ANALYSIS_FLAGS_H_
#define GALLOP_CLIENT_ANALYSIS_FLAGS_H_

#include <CLI/App.hpp>
#include <memory>
#include <string>
#include <vector>

#include "core/analysis_pipeline.h"
#include "core/option_table.h"

namespace gallop::client {

// The analysis option flags registered on one subcommand, so that a command starting from a
// method preset (core/method.h) can apply only the flags the user actually gave.
class AnalysisFlagSet {
 public:
  // Sets in `target` every option whose flag was given on the command line to the value given
  // (parsed and range-checked when the command line was). Call after parsing.
  void ApplyGiven(AnalysisOptions* target) const;
  // Whether any analysis flag was given.
  bool AnyGiven() const;

 private:
  friend AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, const AnalysisOptions& defaults);

  struct Binding {
    const OptionSpec* spec;
    CLI::Option* option;
    // What the flag was bound to (shared: the set is copied after the flags are registered).
    std::shared_ptr<std::string> text;  // number and name flags
    std::shared_ptr<bool> on;           // bool flags (--x and --no-x)
  };
  std::vector<Binding> bindings_;
};

// Registers the analysis flags on `cmd` (--theta1, --tau-s, --frame-rate, ... : the flag column of
// OptionTable(), in its order), each checked against its range or names while parsing, with its
// value in `defaults` shown as the default.
AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, const AnalysisOptions& defaults);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_ANALYSIS_FLAGS_H_
