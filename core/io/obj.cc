// Wavefront OBJ reading and writing. The parser makes one pass over the text with from_chars
// (locale-independent, no per-number allocation), O(file size); the folder reader parses the
// frames in parallel and compares every frame's faces with the first file's, O(M * (V + N)).
#include "core/io/obj.h"

#include <charconv>
#include <cstdio>
#include <optional>
#include <system_error>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/file_util.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// A cursor over one line of OBJ text (without its '\n').
class LineCursor {
 public:
  LineCursor(const char* begin, const char* end) : p_(begin), end_(end) {}

  void SkipSpace() {
    while (p_ < end_ && IsSpace(*p_)) ++p_;
  }
  bool AtEnd() {
    SkipSpace();
    return p_ == end_;
  }
  // The next whitespace-delimited token (empty at the end of the line).
  absl::string_view Token() {
    SkipSpace();
    const char* start = p_;
    while (p_ < end_ && !IsSpace(*p_)) ++p_;
    return absl::string_view(start, static_cast<size_t>(p_ - start));
  }

 private:
  const char* p_;
  const char* end_;
};

bool ParseFloat(absl::string_view token, float* value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  // from_chars accepts a leading '-' but not '+', which some exporters print.
  if (begin < end && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, *value);
  return ec == std::errc() && ptr == end && begin < end;
}

// Parses the vertex index of one face corner ("7", "7/3", "7//2", "-1/-1/-1"), ignoring the
// texture and normal indices.
bool ParseCornerVertex(absl::string_view token, int64_t* index) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  const auto [ptr, ec] = std::from_chars(begin, end, *index);
  return ec == std::errc() && ptr != begin && (ptr == end || *ptr == '/');
}

}  // namespace

absl::StatusOr<MeshFrame> ParseObj(absl::string_view text, absl::string_view source) {
  MeshFrame mesh;
  std::vector<int32_t> corners;  // triangle corners, 3 per triangle, validated at the end
  std::vector<int32_t> polygon;
  int64_t line_number = 0;
  const char* p = text.data();
  const char* const text_end = p + text.size();
  auto error = [&](absl::string_view what) {
    return absl::InvalidArgumentError(absl::StrCat(source, ":", line_number, ": ", what));
  };
  while (p < text_end) {
    ++line_number;
    const char* line_end = p;
    while (line_end < text_end && *line_end != '\n') ++line_end;
    LineCursor cursor(p, line_end);
    p = line_end < text_end ? line_end + 1 : line_end;
    const absl::string_view keyword = cursor.Token();
    if (keyword == "v") {
      float xyz[3];
      for (float& c : xyz) {
        const absl::string_view token = cursor.Token();
        if (token.empty()) return error("vertex has fewer than 3 coordinates");
        if (!ParseFloat(token, &c)) return error(absl::StrCat("bad coordinate '", token, "'"));
      }
      mesh.positions.insert(mesh.positions.end(), xyz, xyz + 3);
    } else if (keyword == "f") {
      const int64_t vertices_so_far = static_cast<int64_t>(mesh.positions.size() / 3);
      polygon.clear();
      while (!cursor.AtEnd()) {
        const absl::string_view token = cursor.Token();
        int64_t index = 0;
        if (!ParseCornerVertex(token, &index)) {
          return error(absl::StrCat("bad face corner '", token, "'"));
        }
        if (index == 0) return error("face uses vertex index 0 (OBJ indices start at 1)");
        // Negative indices count back from the last vertex read so far; positive ones may name
        // vertices defined later in the file, so their range is checked once all are read.
        const int64_t resolved = index > 0 ? index - 1 : vertices_so_far + index;
        if (resolved < 0) {
          return error(absl::StrCat("face corner ", index, " refers before the first vertex (",
                                    vertices_so_far, " read so far)"));
        }
        if (resolved > INT32_MAX) return error(absl::StrCat("face corner ", index, " too large"));
        // Resolved indices go up to INT32_MAX, so messages print them + 1 in 64 bits.
        polygon.push_back(static_cast<int32_t>(resolved));
      }
      if (polygon.size() < 3) {
        return error(absl::StrCat("face has ", polygon.size(), " corners, at least 3 are needed"));
      }
      for (size_t i = 0; i < polygon.size(); ++i) {
        for (size_t j = i + 1; j < polygon.size(); ++j) {
          if (polygon[i] == polygon[j]) {
            return error(absl::StrCat("face repeats vertex ", int64_t{polygon[i]} + 1));
          }
        }
      }
      for (size_t i = 1; i + 1 < polygon.size(); ++i) {
        corners.insert(corners.end(), {polygon[0], polygon[i], polygon[i + 1]});
        mesh.triangle_lines.push_back(static_cast<int32_t>(line_number));
      }
    }
  }
  const int64_t num_vertices = static_cast<int64_t>(mesh.positions.size() / 3);
  mesh.triangles.resize(static_cast<Eigen::Index>(corners.size() / 3), 3);
  for (size_t c = 0; c < corners.size(); ++c) {
    if (corners[c] >= num_vertices) {
      line_number = mesh.triangle_lines[c / 3];
      return error(absl::StrCat("face refers to vertex ", int64_t{corners[c]} + 1,
                                " but the file has ", num_vertices, " vertices"));
    }
    mesh.triangles.data()[c] = corners[c];
  }
  return mesh;
}

absl::StatusOr<MeshFrame> ReadObjFile(const std::filesystem::path& file) {
  GALLOP_ASSIGN_OR_RETURN(const std::string text, ReadFileToString(file));
  return ParseObj(text, file.string());
}

std::string FormatObj(absl::Span<const float> positions, const TriangleMatrix& triangles) {
  std::string out;
  out.reserve(positions.size() * 12 + static_cast<size_t>(triangles.rows()) * 24);
  char buffer[64];
  for (size_t v = 0; v + 2 < positions.size(); v += 3) {
    out += 'v';
    for (int k = 0; k < 3; ++k) {
      buffer[0] = ' ';
      // Shortest representation that parses back to the same float: bit-exact round trips.
      const auto result = std::to_chars(buffer + 1, buffer + sizeof(buffer), positions[v + k]);
      out.append(buffer, result.ptr);
    }
    out += '\n';
  }
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    const int n = std::snprintf(buffer, sizeof(buffer), "f %d %d %d\n", triangles(t, 0) + 1,
                                triangles(t, 1) + 1, triangles(t, 2) + 1);
    out.append(buffer, static_cast<size_t>(n));
  }
  return out;
}

absl::StatusOr<DeformingMesh> ReadObjFolder(const std::filesystem::path& dir) {
  GALLOP_ASSIGN_OR_RETURN(const std::vector<std::filesystem::path> files,
                          ListFramesByNumber(dir, ".obj"));
  return ReadAndStackFrames(files, ReadObjFile, dir.string());
}

absl::Status WriteObjFolder(const DeformingMesh& mesh, const std::filesystem::path& dir) {
  GALLOP_RETURN_IF_ERROR(PrepareEmptyFrameFolder(dir, ".obj"));
  const size_t frame_floats = static_cast<size_t>(mesh.num_vertices()) * 3;
  for (int p = 0; p < mesh.num_frames(); ++p) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%04d.obj", p);
    const absl::Span<const float> frame(mesh.positions().data() + p * frame_floats, frame_floats);
    GALLOP_RETURN_IF_ERROR(WriteStringToFile(dir / name, FormatObj(frame, mesh.triangles())));
  }
  return absl::OkStatus();
}

}  // namespace gallop
