// The synthetic library: every standard body (quadruped.h StandardBodies()) performing every
// motion, the ground truth the tests, benchmarks and demo use for "same motion, different
// shape". All entries share one seed, so two entries of the same motion carry the same joint
// angle curves whatever their bodies (only proportions, resolution and topology differ).
// Cost: one rig per body, then O(M V) per entry; entries are generated in parallel.
#ifndef GALLOP_CORE_SYNTHETIC_LIBRARY_H_
#define GALLOP_CORE_SYNTHETIC_LIBRARY_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/synthetic/quadruped.h"
#include "core/types.h"

namespace gallop::synthetic {

struct SyntheticAnimation {
  // "<body>-<motion>-syn", e.g. "horse-gallop-syn" (the suffix keeps the names apart from the
  // real animations such as "horse-gallop").
  std::string name;
  // BodyShape::name of the body.
  std::string body;
  Motion motion;
  DeformingMesh mesh;
};

struct LibraryOptions {
  // Frames per animation, >= 2 (smaller values are raised to 2). Default 48, as Horse_1.
  int frames = 48;
  // Gait cycles per animation (QuadrupedOptions::cycles). Default 2.
  double cycles = 2;
  // Variation seed shared by every entry (QuadrupedOptions::seed). Default 1.
  uint64_t seed = 1;
  // Body names to include, in this order; empty = every standard body. Names that are not
  // standard bodies are skipped (check them with FindStandardBody()).
  std::vector<std::string> bodies;
  // Motions to include, in this order; empty = AllMotions().
  std::vector<Motion> motions;
};

// The library entry name of `body` performing `motion`: "<body>-<motion>-syn".
std::string SyntheticAnimationName(std::string_view body, Motion motion);

// Body-major list (for each body, each motion). Deterministic: the same options give
// bit-identical meshes. Thread-safe.
std::vector<SyntheticAnimation> GenerateSyntheticLibrary(const LibraryOptions& options = {});

}  // namespace gallop::synthetic

#endif  // GALLOP_CORE_SYNTHETIC_LIBRARY_H_
