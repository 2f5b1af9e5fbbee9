#include "client/segmentation_ply.h"

#include <algorithm>
#include <cmath>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/io/ply.h"
#include "core/status_macros.h"

namespace gallop::client {
namespace {

constexpr double kGoldenRatioConjugate = 0.6180339887498949;

FaceColor HsvToRgb(double h_degrees, double s, double v) {
  const double c = v * s;
  const double hp = std::fmod(h_degrees, 360.0) / 60.0;
  const double x = c * (1 - std::fabs(std::fmod(hp, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1) {
    r = c, g = x;
  } else if (hp < 2) {
    r = x, g = c;
  } else if (hp < 3) {
    g = c, b = x;
  } else if (hp < 4) {
    g = x, b = c;
  } else if (hp < 5) {
    r = x, b = c;
  } else {
    r = c, b = x;
  }
  const double m = v - c;
  auto to_byte = [](double u) {
    return static_cast<uint8_t>(std::clamp(std::lround(u * 255.0), 0L, 255L));
  };
  return {to_byte(r + m), to_byte(g + m), to_byte(b + m)};
}

// The hue walks the band by the golden ratio; the value cycles through three levels on a slower
// period so that indices whose hues nearly coincide still differ in brightness.
FaceColor BandColor(int k, double hue_lo, double hue_hi, double saturation) {
  const double f = std::fmod(k * kGoldenRatioConjugate, 1.0);
  constexpr double kValues[] = {1.0, 0.78, 0.58};
  const double v = kValues[(k / 2) % 3];
  return HsvToRgb(hue_lo + f * (hue_hi - hue_lo), saturation, v);
}

}  // namespace

FaceColor WarmColor(int k) { return BandColor(k, 0.0, 55.0, 0.9); }

FaceColor ColdColor(int k) { return BandColor(k, 120.0, 290.0, 0.75); }

std::vector<FaceColor> KeyFrameFaceColors(const KeyFrame& key_frame) {
  const Graph& g = key_frame.graph;
  std::vector<FaceColor> node_colors(g.num_nodes());
  std::vector<int> rigid;
  int deformed = 0;
  for (int n = 0; n < g.num_nodes(); ++n) {
    if (g.kinds[n] == NodeKind::kDeformed) {
      // Deformed nodes come first, in active_segments order (evolving_graph.h).
      const int segment = deformed < static_cast<int>(key_frame.active_segments.size())
                              ? key_frame.active_segments[deformed]
                              : deformed;
      node_colors[n] = WarmColor(segment);
      ++deformed;
    } else {
      rigid.push_back(n);
    }
  }
  // The first colours of the walk are the most distinct: give them to the largest parts, which
  // are the ones a viewer sees.
  std::stable_sort(rigid.begin(), rigid.end(),
                   [&](int a, int b) { return g.sizes[a] > g.sizes[b]; });
  for (size_t r = 0; r < rigid.size(); ++r) node_colors[rigid[r]] = ColdColor(static_cast<int>(r));
  std::vector<FaceColor> colors(key_frame.node_of_triangle.size(), FaceColor{128, 128, 128});
  for (size_t t = 0; t < colors.size(); ++t) {
    const int node = key_frame.node_of_triangle[t];
    if (node >= 0 && node < g.num_nodes()) colors[t] = node_colors[node];
  }
  return colors;
}

std::string KeyFramePlyName(int index, const KeyFrame& key_frame) {
  return absl::StrFormat("keyframe_%03d_frames_%04d-%04d.ply", index, key_frame.first_frame,
                         key_frame.last_frame);
}

absl::StatusOr<std::vector<std::filesystem::path>> WriteKeyFramePlys(
    const std::filesystem::path& dir, const DeformingMesh& mesh, const EvolvingGraph& graph) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("cannot create folder ", dir.string(), ": ", ec.message()));
  }
  std::vector<std::filesystem::path> written;
  written.reserve(graph.key_frames.size());
  for (size_t k = 0; k < graph.key_frames.size(); ++k) {
    const KeyFrame& key_frame = graph.key_frames[k];
    const std::filesystem::path path = dir / KeyFramePlyName(static_cast<int>(k), key_frame);
    const PositionMatrix positions = mesh.frame(key_frame.first_frame);
    const std::vector<FaceColor> colors = KeyFrameFaceColors(key_frame);
    GALLOP_RETURN_IF_ERROR(WritePlyWithFaceColors(path, positions, mesh.triangles(), colors));
    written.push_back(path);
  }
  return written;
}

}  // namespace gallop::client
