// How ReadDeformingMesh() turns a file that holds animation clips rather than frames (glTF) into
// frames. Inputs made of frames (OBJ, PC2, Draco) ignore it.
#ifndef GALLOP_CORE_IO_READ_OPTIONS_H_
#define GALLOP_CORE_IO_READ_OPTIONS_H_

#include <cstdint>
#include <string>

namespace gallop {

struct DeformingMeshReadOptions {
  // The clip to evaluate: an animation's name, or its index in the file when no animation has
  // that name. Empty: the file's only animation (a file with several is refused, listing them).
  std::string animation;
  // Frames per second at which the clip is sampled, from its first to its last keyframe time;
  // > 0 and finite, or 0 (default) to take one frame at each distinct keyframe time of the clip's
  // samplers (the sorted union of their input times).
  double sample_rate = 0;
  // Most frames x vertices x 3 coordinates the evaluated clip may hold (4 bytes each) before it
  // is refused with RESOURCE_EXHAUSTED; > 0. Default 2^29 (2 GiB of positions).
  int64_t max_coordinates = int64_t{1} << 29;
};

}  // namespace gallop

#endif  // GALLOP_CORE_IO_READ_OPTIONS_H_
