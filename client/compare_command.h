// `gallop compare A B`: how alike the motions of two animations are
// (docs/method.md#smith-waterman), offline. Both are analysed under the chosen method; in pairwise
// mode (the thesis' protocol, the default) a cluster model is fitted on the two animations'
// key-frame graphs alone, in model mode (--model FILE, as written by `gallop train`) the stored
// model labels them. Prints rho with its deltas, the matched frame ranges of the chosen aligner
// (Smith-Waterman, DTW or mDTW of thesis section 5.6.2) and timings; --png-out draws the frame
// distance matrix with all three alignment paths (thesis Figures 5-13 to 5-16).
#ifndef GALLOP_CLIENT_COMPARE_COMMAND_H_
#define GALLOP_CLIENT_COMPARE_COMMAND_H_

#include <CLI/App.hpp>
#include <ostream>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/method_flags.h"
#include "client/similarity_report.h"
#include "core/similarity/motion_model.h"

namespace gallop::client {

enum class Aligner { kSmithWaterman, kDtw, kMdtw };

struct CompareFlags {
  // The two animations, each in any form `gallop analyze` reads.
  std::string a;
  std::string b;
  // Model file for model mode; empty = pairwise mode.
  std::string model;
  Aligner aligner = Aligner::kSmithWaterman;
  bool json = false;
  // When not empty: PNG of the frame distance matrix (rows: A's frames, columns: B's) with the
  // Smith-Waterman (black), DTW (green) and mDTW (magenta) paths.
  std::string png_out;
  MethodFlags method;
};

// Registers the subcommand and its flags on `app`, bound to `flags` (which must outlive
// parsing). Returns the subcommand.
CLI::App* AddCompareCommand(CLI::App& app, CompareFlags& flags);

// The comparison of two analysed animations, without any file I/O. `model` is null in pairwise
// mode. `aligner` chooses which alignment fills matched_frames (rho is always Smith-Waterman's).
// INVALID_ARGUMENT from the model fit (MotionModel::Train) in pairwise mode.
absl::StatusOr<CompareReport> CompareAnimations(const AnalyzedAnimation& a,
                                                const AnalyzedAnimation& b,
                                                const MethodOptions& method,
                                                const MotionModel* model, Aligner aligner);

// Runs the command: the report goes to `out`, the stage log (when enabled) to `log`. Errors
// name the file at fault: NOT_FOUND for a missing input or model, the reader's status for a
// corrupt one, DATA_LOSS for a corrupt model, a usage error for bad option values.
absl::Status RunCompare(const CompareFlags& flags, std::ostream& out, std::ostream& log);

// "sw", "dtw" or "mdtw".
const char* AlignerName(Aligner aligner);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_COMPARE_COMMAND_H_
