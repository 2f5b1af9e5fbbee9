// PLY reading (ascii, binary_little_endian and binary_big_endian, version 1.0): the header is
// parsed into elements and properties, every count is checked against the bytes that remain
// before anything is sized by it, and the body is read element by element, keeping the vertex
// element's x, y, z and the face element's vertex index lists; O(file size).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "core/coding.h"
#include "core/io/file_util.h"
#include "core/io/ply.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

enum class Format { kAscii, kLittleEndian, kBigEndian };

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

struct Property {
  std::string name;
  Type type = Type::kFloat32;  // of the value, or of each list entry
  bool is_list = false;
  Type count_type = Type::kUint8;  // lists only
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  size_t body_offset = 0;
};

std::optional<Type> TypeNamed(absl::string_view name) {
  if (name == "char" || name == "int8") return Type::kInt8;
  if (name == "uchar" || name == "uint8") return Type::kUint8;
  if (name == "short" || name == "int16") return Type::kInt16;
  if (name == "ushort" || name == "uint16") return Type::kUint16;
  if (name == "int" || name == "int32") return Type::kInt32;
  if (name == "uint" || name == "uint32") return Type::kUint32;
  if (name == "float" || name == "float32") return Type::kFloat32;
  if (name == "double" || name == "float64") return Type::kFloat64;
  return std::nullopt;
}

int SizeOf(Type type) {
  switch (type) {
    case Type::kInt8:
    case Type::kUint8:
      return 1;
    case Type::kInt16:
    case Type::kUint16:
      return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 1;
}

bool IsInteger(Type type) { return type != Type::kFloat32 && type != Type::kFloat64; }

absl::StatusOr<uint64_t> ParseCount(absl::string_view token) {
  uint64_t value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size()) {
    return absl::InvalidArgumentError(absl::StrCat("count '", token, "' is not a number"));
  }
  return value;
}

// Reads the header up to and including its "end_header" line.
absl::StatusOr<Header> ParseHeader(absl::string_view bytes, const std::string& where) {
  Header header;
  size_t at = 0;
  int line_number = 0;
  bool have_format = false;
  while (true) {
    const size_t end = bytes.find('\n', at);
    if (end == absl::string_view::npos) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": header has no end_header line"));
    }
    ++line_number;
    const absl::string_view line = absl::StripAsciiWhitespace(bytes.substr(at, end - at));
    at = end + 1;
    const std::vector<absl::string_view> words =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    const auto fail = [&](absl::string_view what) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": header line ", line_number, ": ", what));
    };
    if (line_number == 1) {
      if (line != "ply") return fail("not a PLY file (no 'ply' magic)");
      continue;
    }
    if (words.empty() || words[0] == "comment" || words[0] == "obj_info") continue;
    if (words[0] == "end_header") break;
    if (words[0] == "format") {
      if (words.size() != 3 || words[2] != "1.0") return fail("expected 'format <kind> 1.0'");
      if (words[1] == "ascii") {
        header.format = Format::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.format = Format::kLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.format = Format::kBigEndian;
      } else {
        return fail(absl::StrCat("unknown format '", words[1], "'"));
      }
      have_format = true;
    } else if (words[0] == "element") {
      if (words.size() != 3) return fail("expected 'element <name> <count>'");
      absl::StatusOr<uint64_t> count = ParseCount(words[2]);
      if (!count.ok()) return fail(count.status().message());
      header.elements.push_back({std::string(words[1]), *count, {}});
    } else if (words[0] == "property") {
      if (header.elements.empty()) return fail("property before any element");
      Property property;
      if (words.size() == 5 && words[1] == "list") {
        const std::optional<Type> count_type = TypeNamed(words[2]);
        const std::optional<Type> type = TypeNamed(words[3]);
        if (!count_type || !type) return fail("unknown property type");
        if (!IsInteger(*count_type)) return fail("list count type must be an integer type");
        property = {std::string(words[4]), *type, true, *count_type};
      } else if (words.size() == 3) {
        const std::optional<Type> type = TypeNamed(words[1]);
        if (!type) return fail(absl::StrCat("unknown property type '", words[1], "'"));
        property = {std::string(words[2]), *type, false, Type::kUint8};
      } else {
        return fail("expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      return fail(absl::StrCat("unknown keyword '", words[0], "'"));
    }
  }
  if (!have_format)
    return absl::InvalidArgumentError(absl::StrCat(where, ": header has no format"));
  header.body_offset = at;
  return header;
}

// Values of the body in the header's format. Every read checks the bytes left; a failed read
// leaves the reader unusable (the caller stops at the first error).
class BodyReader {
 public:
  BodyReader(absl::string_view body, Format format) : body_(body), format_(format) {}

  size_t remaining() const { return body_.size() - at_; }

  // The next value of `type`, as a double (exact for every integer type).
  bool Next(Type type, double* value) {
    if (format_ == Format::kAscii) return NextToken(value);
    const int size = SizeOf(type);
    if (remaining() < static_cast<size_t>(size)) return false;
    const char* src = body_.data() + at_;
    const uint64_t bits = format_ == Format::kLittleEndian ? DecodeLittleEndian(src, size)
                                                           : DecodeBigEndian(src, size);
    at_ += size;
    switch (type) {
      case Type::kInt8:
        *value = static_cast<int8_t>(bits);
        break;
      case Type::kUint8:
        *value = static_cast<uint8_t>(bits);
        break;
      case Type::kInt16:
        *value = static_cast<int16_t>(bits);
        break;
      case Type::kUint16:
        *value = static_cast<uint16_t>(bits);
        break;
      case Type::kInt32:
        *value = static_cast<int32_t>(bits);
        break;
      case Type::kUint32:
        *value = static_cast<uint32_t>(bits);
        break;
      case Type::kFloat32:
        *value = std::bit_cast<float>(static_cast<uint32_t>(bits));
        break;
      case Type::kFloat64:
        *value = std::bit_cast<double>(bits);
        break;
    }
    return true;
  }

 private:
  bool NextToken(double* value) {
    while (at_ < body_.size() && absl::ascii_isspace(static_cast<unsigned char>(body_[at_]))) ++at_;
    size_t end = at_;
    while (end < body_.size() && !absl::ascii_isspace(static_cast<unsigned char>(body_[end]))) {
      ++end;
    }
    if (end == at_) return false;
    const auto [ptr, ec] = std::from_chars(body_.data() + at_, body_.data() + end, *value);
    if (ec != std::errc() || ptr != body_.data() + end) return false;
    at_ = end;
    return true;
  }

  absl::string_view body_;
  Format format_;
  size_t at_ = 0;
};

// The fewest body bytes one item of `element` takes: a binary value its size (a list its count),
// an ascii value one character and a separator.
uint64_t MinItemBytes(const Element& element, Format format) {
  uint64_t bytes = 0;
  for (const Property& p : element.properties) {
    bytes += format == Format::kAscii ? 2 : SizeOf(p.is_list ? p.count_type : p.type);
  }
  return bytes;
}

// Reads one element's items into `mesh` when it is the vertex or face element, else skips them.
absl::Status ReadElement(const Element& element, Format format, const std::string& where,
                         BodyReader* reader, MeshFrame* mesh) {
  const uint64_t min_bytes = MinItemBytes(element, format);
  if (min_bytes > 0 && element.count > reader->remaining() / min_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": element ", element.name, " declares ", element.count,
                     " items, more than the remaining ", reader->remaining(), " bytes can hold"));
  }
  const bool is_vertex = element.name == "vertex";
  const bool is_face = element.name == "face";
  int xyz[3] = {-1, -1, -1};
  int indices = -1;
  for (int i = 0; i < static_cast<int>(element.properties.size()); ++i) {
    const Property& p = element.properties[i];
    if (is_vertex && !p.is_list && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z') {
      xyz[p.name[0] - 'x'] = i;
    }
    if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
      indices = i;
    }
  }
  if (is_vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": element vertex lacks one of the properties x, y, z"));
  }
  if (is_face && indices < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": element face has no list property vertex_indices"));
  }
  if (element.properties.empty()) return absl::OkStatus();  // items without bytes
  if (is_vertex) {
    if (element.count > static_cast<uint64_t>(std::numeric_limits<int>::max() / 3)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": element vertex declares ", element.count, " vertices"));
    }
    mesh->positions.assign(element.count * 3, 0.0f);
  }
  std::vector<int> corners;
  std::vector<int> triangle_corners;
  for (uint64_t item = 0; item < element.count; ++item) {
    const auto truncated = [&] {
      return absl::InvalidArgumentError(absl::StrCat(where, ": element ", element.name, " item ",
                                                     item, ": truncated or malformed value"));
    };
    for (int i = 0; i < static_cast<int>(element.properties.size()); ++i) {
      const Property& p = element.properties[i];
      double value = 0;
      if (!p.is_list) {
        if (!reader->Next(p.type, &value)) return truncated();
        for (int k = 0; k < 3; ++k) {
          if (is_vertex && i == xyz[k]) mesh->positions[item * 3 + k] = static_cast<float>(value);
        }
        continue;
      }
      double length = 0;
      if (!reader->Next(p.count_type, &length)) return truncated();
      if (length < 0 || length != std::floor(length) ||
          length > static_cast<double>(reader->remaining())) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": element ", element.name, " item ",
                                                       item, ": list length ", length,
                                                       " exceeds the remaining data"));
      }
      const bool keep = is_face && i == indices;
      if (keep) corners.clear();
      for (int64_t j = 0; j < static_cast<int64_t>(length); ++j) {
        if (!reader->Next(p.type, &value)) return truncated();
        if (!keep) continue;
        if (value < 0 || value != std::floor(value) || value > std::numeric_limits<int>::max()) {
          return absl::InvalidArgumentError(
              absl::StrCat(where, ": face ", item, ": vertex index ", value, " is not valid"));
        }
        corners.push_back(static_cast<int>(value));
      }
      if (!keep) continue;
      if (corners.size() < 3) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": face ", item, " has ", corners.size(), " corners, expected 3+"));
      }
      for (size_t c = 1; c + 1 < corners.size(); ++c) {  // fan (0, c, c + 1)
        triangle_corners.insert(triangle_corners.end(), {corners[0], corners[c], corners[c + 1]});
      }
    }
  }
  if (is_face) {
    mesh->triangles.resize(static_cast<Eigen::Index>(triangle_corners.size() / 3), 3);
    for (size_t c = 0; c < triangle_corners.size(); ++c) {
      mesh->triangles(static_cast<Eigen::Index>(c / 3), static_cast<Eigen::Index>(c % 3)) =
          triangle_corners[c];
    }
  }
  return absl::OkStatus();
}

// Every triangle's corners are distinct vertices of the mesh.
absl::Status CheckTriangles(const MeshFrame& mesh, const std::string& where) {
  for (Eigen::Index t = 0; t < mesh.triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.triangles(t, k) >= mesh.num_vertices()) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": triangle ", t,
                                                       " refers to vertex ", mesh.triangles(t, k),
                                                       ", outside [0, ", mesh.num_vertices(), ")"));
      }
    }
    const auto& r = mesh.triangles.row(t);
    if (r(0) == r(1) || r(1) == r(2) || r(0) == r(2)) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": triangle ", t, " repeats a vertex (",
                                                     r(0), ", ", r(1), ", ", r(2), ")"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<MeshFrame> ParsePly(absl::string_view bytes, absl::string_view source) {
  const std::string where(source);
  GALLOP_ASSIGN_OR_RETURN(const Header header, ParseHeader(bytes, where));
  BodyReader reader(bytes.substr(header.body_offset), header.format);
  MeshFrame mesh;
  bool have_vertex = false, have_face = false;
  for (const Element& element : header.elements) {
    GALLOP_RETURN_IF_ERROR(ReadElement(element, header.format, where, &reader, &mesh));
    have_vertex = have_vertex || element.name == "vertex";
    have_face = have_face || element.name == "face";
  }
  if (!have_vertex || !have_face) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": needs both a vertex and a face element"));
  }
  GALLOP_RETURN_IF_ERROR(CheckTriangles(mesh, where));
  return mesh;
}

absl::StatusOr<MeshFrame> ReadPlyFile(const std::filesystem::path& file) {
  GALLOP_ASSIGN_OR_RETURN(const std::string bytes, ReadFileToString(file));
  return ParsePly(bytes, file.string());
}

absl::StatusOr<DeformingMesh> ReadPlyFolder(const std::filesystem::path& dir) {
  GALLOP_ASSIGN_OR_RETURN(const std::vector<std::filesystem::path> files,
                          ListFramesByNumber(dir, ".ply"));
  return ReadAndStackFrames(files, ReadPlyFile, dir.string());
}

}  // namespace gallop
