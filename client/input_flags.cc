#include "client/input_flags.h"

#include <CLI/CLI.hpp>

namespace gallop::client {

void AddInputFlags(CLI::App* cmd, DeformingMeshReadOptions& options) {
  cmd->add_option(
         "--animation", options.animation,
         "glTF and FBX input: the animation to read, by name or index (needed when the file "
         "holds several)")
      ->type_name("NAME|INDEX");
  cmd->add_option(
         "--sample-rate", options.sample_rate,
         "glTF and FBX input: sample the animation at this many frames per second instead of at "
         "its keyframe times (0: keyframe times)")
      ->check(CLI::NonNegativeNumber)
      ->type_name("FPS")
      ->capture_default_str();
}

}  // namespace gallop::client
