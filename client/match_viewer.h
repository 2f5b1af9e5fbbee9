// The match viewer (`gallop rank|query --html-out DIR`): a folder holding one page that shows
// the query and its best matches side by side as meshes coloured by spatio-temporal segment
// (the colours of segmentation_ply.h), playing in sync over the matched frame ranges, with each
// match's rank, score, rho, E-value (when known) and matched ranges. The page opens from file://
// with no server and no network: three.js and the data are files of the folder
// (docs/formats.md#match-viewer).
//
// The data is cut to what a browser holds comfortably: at most kMaxMatchPanels matches, and per
// animation only the frames of its matched span (all frames when nothing matched), evenly
// subsampled to at most MaxShownFrames().
#ifndef GALLOP_CLIENT_MATCH_VIEWER_H_
#define GALLOP_CLIENT_MATCH_VIEWER_H_

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/segmentation_ply.h"
#include "client/similarity_report.h"
#include "core/analysis/evolving_graph.h"
#include "core/types.h"

namespace gallop::client {

// Chromium keeps 16 WebGL contexts per page: one per panel, the query's included.
inline constexpr int kMaxMatchPanels = 12;
// Frames shipped per animation, at most.
inline constexpr int kMaxShownFrames = 120;
// Bytes of float positions shipped per animation, at most (fewer frames for larger meshes).
inline constexpr int64_t kShownPositionBytes = int64_t{16} << 20;

// A key frame as the page colours it: its frames and one colour per triangle.
struct ViewerKeyFrame {
  FrameRange frames;
  std::vector<FaceColor> colors;
};

// One panel's animation. `mesh` is not owned and must outlive the call that reads it.
struct ViewerAnimation {
  std::string name;
  const DeformingMesh* mesh = nullptr;
  // Empty when the segmentation is not known (the mesh is drawn grey).
  std::vector<ViewerKeyFrame> key_frames;
};

struct ViewerMatch {
  int rank = 0;  // 1 = best
  double score = 0;
  double rho = 0;
  std::optional<double> e_value;
  std::optional<double> histogram_affinity;
  // DTW/MDTW only: the warping path's mean key-frame distance (then score and rho are not).
  std::optional<double> distance;
  MatchedFrames matched_frames;  // query frames (first) against this match's (second)
  ViewerAnimation animation;
};

struct MatchViewerPage {
  std::string title;
  ViewerAnimation query;
  std::vector<ViewerMatch> matches;  // best first
};

// `key_frames` (an EvolvingGraph's) with KeyFrameFaceColors.
std::vector<ViewerKeyFrame> ViewerKeyFrames(const std::vector<KeyFrame>& key_frames);

// Frames shipped of a mesh with `num_vertices` vertices: kMaxShownFrames, fewer when
// kShownPositionBytes would not hold them, at least 1.
int MaxShownFrames(int num_vertices);

// `count` frames spread evenly over [span.first, span.last], both ends included, ascending, no
// repeats (fewer when the span is shorter). `count` >= 1; the span must be non-empty.
std::vector<int> SpreadFrames(FrameRange span, int count);

// The page's data, the object matches.js assigns to window.GALLOP_MATCHES: title, query and
// matches[{rank, score, rho, e_value, histogram_affinity, distance, matched_frames[{query: {first,
// last}, match: {first, last}}], animation}], where an animation is {name, frames, vertices,
// triangles, triangle_indices, shown_frames[], positions, key_frames[{first, last, colors}]}
// (base64: uint32 triangle corners, float32 xyz per vertex per shown frame, RGB bytes per
// triangle; all little-endian). Only the first kMaxMatchPanels matches go in.
// INVALID_ARGUMENT naming the animation when a mesh is missing, a matched range lies outside
// its animation's frames, or a key frame's colours or frames do not fit its mesh.
absl::StatusOr<nlohmann::ordered_json> MatchViewerData(const MatchViewerPage& page);

// Writes index.html, match_viewer.js, three.js and matches.js into `dir` (created if missing;
// files of those names are replaced). Errors: MatchViewerData's, and ones naming the path (the
// errno's code) when the folder or a file cannot be written.
absl::Status WriteMatchViewer(const std::filesystem::path& dir, const MatchViewerPage& page);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_MATCH_VIEWER_H_
