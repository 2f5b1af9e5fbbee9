// The analysis option flags (docs/method.md#parameters and the extensions of AnalysisOptions) that
// every command analysing animations takes.
#ifndef GALLOP_CLIENT_ANALYSIS_FLAGS_H_
#define GALLOP_CLIENT_ANALYSIS_FLAGS_H_

#include <CLI/App.hpp>
#include <vector>

#include "core/analysis_pipeline.h"

namespace gallop::client {

// The analysis option flags registered on one subcommand, so that a command starting from a
// method preset (core/method.h) can apply only the flags the user actually gave.
class AnalysisFlagSet {
 public:
  // Copies into `target` every option whose flag was given on the command line, reading its
  // value from `parsed` (the AnalysisOptions the flags were bound to). Call after parsing.
  void ApplyGiven(const AnalysisOptions& parsed, AnalysisOptions* target) const;
  // Whether any analysis flag was given.
  bool AnyGiven() const;

 private:
  friend AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, AnalysisOptions& options);

  struct Binding {
    CLI::Option* option;
    void (*copy)(const AnalysisOptions& from, AnalysisOptions* to);
  };
  std::vector<Binding> bindings_;
};

// Registers the analysis flags (--theta1, --theta2, --tau-s, --min-segment-voxels,
// --fill-holes-fraction, --min-segment-fraction, --min-segment-seconds, --previous-lag-seconds,
// --hysteresis-ratio, --temporal-first, --min-key-frame-fraction, --local-footprints,
// --hole-fraction, --merge-isomorphic-key-frames, --min-footprint-fraction, --surface-smoothing,
// --auto-smoothing-noise, --noise-floor, --temporal-smoothing, --rest-frame, --frame-rate,
// --normalization, --degenerate-ratio) on `cmd`, bound to `options` (which must outlive parsing;
// its values are the defaults shown).
AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, AnalysisOptions& options);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_ANALYSIS_FLAGS_H_
