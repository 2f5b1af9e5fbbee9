// `gallop train PATH... --out model.bin`: fits the cluster model of docs/method.md#cluster-model on
// the key-frame graphs of a corpus of animations, offline, and writes its versioned blob
// (MotionModel::Serialize) for `gallop compare --model` and `gallop rank --model`. The model
// only labels graphs made the same way: compare and rank must use the method (and analysis
// flags) the model was trained with; the summary names it.
#ifndef GALLOP_CLIENT_TRAIN_COMMAND_H_
#define GALLOP_CLIENT_TRAIN_COMMAND_H_

#include <CLI/App.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/method_flags.h"
#include "client/similarity_report.h"
#include "core/similarity/motion_model.h"

namespace gallop::client {

struct TrainFlags {
  // Animations (a folder with .pc2 files stands for each .obj + .pc2 pair in it).
  std::vector<std::string> inputs;
  // Model file to write (replaced if it exists).
  std::string out;
  bool json = false;
  MethodFlags method;
};

// Registers the subcommand and its flags on `app`, bound to `flags` (which must outlive
// parsing). Returns the subcommand.
CLI::App* AddTrainCommand(CLI::App& app, TrainFlags& flags);

// The model of the key-frame graphs of `corpus` (in corpus order) under method.model.
// INVALID_ARGUMENT from MotionModel::Train (e.g. options out of range).
absl::StatusOr<MotionModel> TrainOnAnimations(const std::vector<AnalyzedAnimation>& corpus,
                                              const MethodOptions& method);

// Runs the command: the summary goes to `out`, the stage log (when enabled) to `log`. Errors
// name the file at fault (inputs as RunCompare; the output file's write error).
absl::Status RunTrain(const TrainFlags& flags, std::ostream& out, std::ostream& log);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_TRAIN_COMMAND_H_
