// The analysis option flags (docs/method.md#parameters and the extensions of AnalysisOptions) that
// every command analysing animations takes: one per entry of the option table
// (core/option_table.h) that names a flag, with its help, range and names from the table.
#ifndef GALLOP_CLIENT_ANALYSIS_FLAGS_H_
#define GALLOP_CLIENT_ANALYSIS_FLAGS_H_

#include <CLI/App.hpp>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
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
  // The options whose flag was given, with the value given, in the order of OptionTable().
  std::vector<std::pair<const OptionSpec*, OptionValue>> Given() const;

 private:
  friend AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, const std::optional<AnalysisOptions>&,
                                          const std::function<bool(const OptionSpec&)>&);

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

// The same for the entries `include` accepts only. With `defaults` nullopt no default is shown:
// for a command whose options left unset take someone else's defaults (an upload's, the
// server's).
AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, const std::optional<AnalysisOptions>& defaults,
                                 const std::function<bool(const OptionSpec&)>& include);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_ANALYSIS_FLAGS_H_
