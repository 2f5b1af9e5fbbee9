// `gallop synth --out DIR`: writes the synthetic library (core/synthetic/library.h) and the two
// bending tubes of thesis Figures 5-20 and 5-22 (core/synthetic/tube.h) to files, in any of the
// input forms `gallop analyze` and the server read, so people can look at them or ingest them.
#ifndef GALLOP_CLIENT_SYNTH_COMMAND_H_
#define GALLOP_CLIENT_SYNTH_COMMAND_H_

#include <CLI/App.hpp>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace gallop::client {

enum class SynthFormat {
  kObjPc2,  // DIR/NAME.obj + DIR/NAME.pc2
  kDrc,     // DIR/NAME/frame_NNNN.drc
  kObjDir,  // DIR/NAME/frame_NNNN.obj
};

struct SynthFlags {
  std::string out;
  SynthFormat format = SynthFormat::kObjPc2;
  // Frames per library animation (the tubes keep their own 60: their schedules are keyed to
  // frames). Default: the library's 48.
  int frames = 48;
  // Gait cycles per library animation. Default: the library's 2.
  double cycles = 2;
  // Variation seed shared by the library's animations. Default: the library's 1.
  uint64_t seed = 1;
  // Only these bodies / motions (names as the library spells them); empty = all.
  std::vector<std::string> bodies;
  std::vector<std::string> motions;
  // Leave out the two tubes.
  bool no_tubes = false;
};

// Names of the two tubes as written: "tube-figure-5-20" and "tube-figure-5-22".
inline constexpr const char* kTube520Name = "tube-figure-5-20";
inline constexpr const char* kTube522Name = "tube-figure-5-22";

// Registers the subcommand on `app`, bound to `flags` (which must outlive parsing).
CLI::App* AddSynthCommand(CLI::App& app, SynthFlags& flags);

// Writes every selected animation and prints one line per file set written (name, frames,
// vertices, triangles, path) to `out`. A usage error for an unknown body or motion name; I/O
// errors name the file.
absl::Status RunSynth(const SynthFlags& flags, std::ostream& out);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_SYNTH_COMMAND_H_
