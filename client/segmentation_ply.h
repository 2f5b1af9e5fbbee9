// Per-face colours of a key frame's spatial segmentation and one PLY per key frame, for looking
// at an analysis in any mesh viewer: deformed nodes are warm (reds, oranges, yellows; one colour
// per spatio-temporal segment, so a segment keeps its colour across key frames), rigid nodes are
// cold (greens, blues, purples; one colour per node, the most distinct ones for the largest).
// Colours come from a golden-ratio walk over a hue band, so neighbouring indices differ strongly.
// O(N) per key frame.
#ifndef GALLOP_CLIENT_SEGMENTATION_PLY_H_
#define GALLOP_CLIENT_SEGMENTATION_PLY_H_

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/analysis/evolving_graph.h"
#include "core/types.h"

namespace gallop::client {

using FaceColor = std::array<uint8_t, 3>;

// Colour k (k >= 0) of the warm band (hue 0-55 degrees) and of the cold band (hue 120-290
// degrees). Distinct for the first 30 k at least; deterministic.
FaceColor WarmColor(int k);
FaceColor ColdColor(int k);

// One colour per triangle of `key_frame` (node_of_triangle.size() entries): a deformed node takes
// WarmColor(its segment index), the rigid node of size rank r (largest first, ties by node index)
// ColdColor(r). A triangle whose node is out of range is grey.
std::vector<FaceColor> KeyFrameFaceColors(const KeyFrame& key_frame);

// "keyframe_003_frames_0012-0020.ply" for key frame 3 spanning frames 12-20.
std::string KeyFramePlyName(int index, const KeyFrame& key_frame);

// Writes one PLY per key frame of `graph` into `dir` (created if missing), each with the
// positions of the key frame's first frame and KeyFrameFaceColors. Returns the files written, in
// key-frame order. Errors from creating the folder or writing a file name the path.
absl::StatusOr<std::vector<std::filesystem::path>> WriteKeyFramePlys(
    const std::filesystem::path& dir, const DeformingMesh& mesh, const EvolvingGraph& graph);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_SEGMENTATION_PLY_H_
