#include "client/match_viewer.h"

#include <algorithm>
#include <bit>
#include <nlohmann/json.hpp>
#include <system_error>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/viewer/viewer_assets.h"
#include "core/io/file_util.h"
#include "core/status_macros.h"

namespace gallop::client {
namespace {

// The page reads the arrays as typed arrays of the browser, which are little-endian everywhere
// Gallop runs.
static_assert(std::endian::native == std::endian::little);

std::string Base64Of(const void* data, size_t bytes) {
  return absl::Base64Escape(absl::string_view(static_cast<const char*>(data), bytes));
}

nlohmann::ordered_json RangeJson(FrameRange r) { return {{"first", r.first}, {"last", r.last}}; }

bool Within(FrameRange r, int frames) {
  return 0 <= r.first && r.first <= r.last && r.last < frames;
}

// The frames a panel needs: the hull of its matched ranges, or every frame when none.
FrameRange Hull(const std::vector<FrameRange>& ranges, int frames) {
  if (ranges.empty()) return {0, frames - 1};
  FrameRange hull = ranges.front();
  for (const FrameRange& r : ranges) {
    hull.first = std::min(hull.first, r.first);
    hull.last = std::max(hull.last, r.last);
  }
  return hull;
}

absl::StatusOr<nlohmann::ordered_json> AnimationJson(const ViewerAnimation& a,
                                                     const std::vector<FrameRange>& ranges) {
  if (a.mesh == nullptr) return absl::InvalidArgumentError(absl::StrCat(a.name, ": no mesh"));
  const DeformingMesh& mesh = *a.mesh;
  const int frames = mesh.num_frames();
  for (const FrameRange& r : ranges) {
    if (!Within(r, frames)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: matched frames %d-%d outside its %d frames", a.name, r.first, r.last, frames));
    }
  }
  const size_t triangles = static_cast<size_t>(mesh.num_triangles());
  nlohmann::ordered_json key_frames = nlohmann::ordered_json::array();
  for (size_t k = 0; k < a.key_frames.size(); ++k) {
    const ViewerKeyFrame& kf = a.key_frames[k];
    if (kf.colors.size() != triangles || !Within(kf.frames, frames)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: key frame %d (frames %d-%d, %d colours) does not fit a mesh of %d frames and %d "
          "triangles",
          a.name, k, kf.frames.first, kf.frames.last, kf.colors.size(), frames, triangles));
    }
  }
  const std::vector<int> shown =
      SpreadFrames(Hull(ranges, frames), MaxShownFrames(mesh.num_vertices()));
  // Only the key frames the shown frames fall in.
  for (const ViewerKeyFrame& kf : a.key_frames) {
    const auto it = std::lower_bound(shown.begin(), shown.end(), kf.frames.first);
    if (it == shown.end() || *it > kf.frames.last) continue;
    key_frames.push_back({{"first", kf.frames.first},
                          {"last", kf.frames.last},
                          {"colors", Base64Of(kf.colors.data(), kf.colors.size() * 3)}});
  }
  const size_t floats_per_frame = static_cast<size_t>(mesh.num_vertices()) * 3;
  std::vector<float> positions;
  positions.reserve(shown.size() * floats_per_frame);
  for (const int f : shown) {
    const float* begin = mesh.positions().data() + static_cast<size_t>(f) * floats_per_frame;
    positions.insert(positions.end(), begin, begin + floats_per_frame);
  }
  return nlohmann::ordered_json{
      {"name", a.name},
      {"frames", frames},
      {"vertices", mesh.num_vertices()},
      {"triangles", mesh.num_triangles()},
      {"triangle_indices", Base64Of(mesh.triangles().data(), triangles * 3 * sizeof(int32_t))},
      {"shown_frames", shown},
      {"positions", Base64Of(positions.data(), positions.size() * sizeof(float))},
      {"key_frames", std::move(key_frames)}};
}

nlohmann::ordered_json OptionalJson(const std::optional<double>& x) {
  return x ? nlohmann::ordered_json(*x) : nlohmann::ordered_json(nullptr);
}

}  // namespace

std::vector<ViewerKeyFrame> ViewerKeyFrames(const std::vector<KeyFrame>& key_frames) {
  std::vector<ViewerKeyFrame> out;
  out.reserve(key_frames.size());
  for (const KeyFrame& kf : key_frames) {
    out.push_back({{kf.first_frame, kf.last_frame}, KeyFrameFaceColors(kf)});
  }
  return out;
}

int MaxShownFrames(int num_vertices) {
  const int64_t frame_bytes = std::max<int64_t>(1, num_vertices) * 3 * int64_t{sizeof(float)};
  return static_cast<int>(
      std::clamp<int64_t>(kShownPositionBytes / frame_bytes, 1, int64_t{kMaxShownFrames}));
}

std::vector<int> SpreadFrames(FrameRange span, int count) {
  const int length = span.last - span.first + 1;
  count = std::clamp(count, 1, std::max(1, length));
  std::vector<int> frames;
  frames.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    // Rounded, so both ends are hit; steps are >= 1 because count <= length.
    const int64_t offset =
        count == 1 ? 0 : (int64_t{i} * (length - 1) + (count - 1) / 2) / (count - 1);
    frames.push_back(span.first + static_cast<int>(offset));
  }
  return frames;
}

absl::StatusOr<nlohmann::ordered_json> MatchViewerData(const MatchViewerPage& page) {
  const size_t shown = std::min(page.matches.size(), static_cast<size_t>(kMaxMatchPanels));
  std::vector<FrameRange> query_ranges;
  nlohmann::ordered_json matches = nlohmann::ordered_json::array();
  for (size_t i = 0; i < shown; ++i) {
    const ViewerMatch& m = page.matches[i];
    std::vector<FrameRange> ranges;
    nlohmann::ordered_json blocks = nlohmann::ordered_json::array();
    for (const auto& [q, t] : m.matched_frames) {
      query_ranges.push_back(q);
      ranges.push_back(t);
      blocks.push_back({{"query", RangeJson(q)}, {"match", RangeJson(t)}});
    }
    GALLOP_ASSIGN_OR_RETURN(nlohmann::ordered_json animation, AnimationJson(m.animation, ranges));
    matches.push_back({{"rank", m.rank},
                       {"score", m.score},
                       {"rho", m.rho},
                       {"e_value", OptionalJson(m.e_value)},
                       {"histogram_affinity", OptionalJson(m.histogram_affinity)},
                       {"distance", OptionalJson(m.distance)},
                       {"matched_frames", std::move(blocks)},
                       {"animation", std::move(animation)}});
  }
  GALLOP_ASSIGN_OR_RETURN(nlohmann::ordered_json query, AnimationJson(page.query, query_ranges));
  return nlohmann::ordered_json{
      {"title", page.title}, {"query", std::move(query)}, {"matches", std::move(matches)}};
}

absl::Status WriteMatchViewer(const std::filesystem::path& dir, const MatchViewerPage& page) {
  GALLOP_ASSIGN_OR_RETURN(const nlohmann::ordered_json data, MatchViewerData(page));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("cannot create folder ", dir.string(), ": ", ec.message()));
  }
  // A classic script, not JSON to fetch: Chromium refuses fetch() from a file:// page.
  const std::string script = absl::StrCat("window.GALLOP_MATCHES = ", data.dump(), ";\n");
  for (const auto& [name, text] :
       {std::pair<const char*, std::string_view>{"index.html", kMatchViewerHtml},
        {"match_viewer.js", kMatchViewerJs},
        {"three.js", kThreeJs},
        {"matches.js", script}}) {
    GALLOP_RETURN_IF_ERROR(
        WriteStringToFile(dir / name, absl::string_view(text.data(), text.size())));
  }
  return absl::OkStatus();
}

}  // namespace gallop::client
