#include "core/io/draco_header.h"

#include <cstring>

#include "absl/strings/str_cat.h"

namespace gallop {
namespace {

constexpr uint16_t kMetadataFlag = 0x8000;
constexpr uint8_t kTriangularMesh = 1;
constexpr uint8_t kSequential = 0;
constexpr uint8_t kEdgebreaker = 1;
// Nesting of metadata elements this reader follows; deeper streams are left to the decoder.
constexpr int kMaxMetadataDepth = 32;

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}

  bool U8(uint8_t* v) {
    if (at_ >= bytes_.size()) return false;
    *v = static_cast<uint8_t>(bytes_[at_++]);
    return true;
  }
  bool U16(uint16_t* v) {
    uint8_t lo = 0, hi = 0;
    if (!U8(&lo) || !U8(&hi)) return false;
    *v = static_cast<uint16_t>(lo | (hi << 8));
    return true;
  }
  // Draco's varint: 7 bits per byte, least significant first; at most 10 bytes.
  bool Var(uint64_t* v) {
    *v = 0;
    for (int shift = 0; shift < 70; shift += 7) {
      uint8_t b = 0;
      if (!U8(&b)) return false;
      *v |= uint64_t{b & 0x7Fu} << shift;
      if ((b & 0x80) == 0) return true;
    }
    return false;
  }
  bool Skip(uint64_t n) {
    if (n > bytes_.size() - at_) return false;
    at_ += n;
    return true;
  }
  // A key or value: one length byte, then that many bytes.
  bool SkipSized() {
    uint8_t n = 0;
    return U8(&n) && Skip(n);
  }

 private:
  std::string_view bytes_;
  size_t at_ = 0;
};

bool SkipMetadataElement(Reader& r, int depth) {
  if (depth > kMaxMetadataDepth) return false;
  uint64_t entries = 0;
  if (!r.Var(&entries)) return false;
  for (uint64_t i = 0; i < entries; ++i) {
    if (!r.SkipSized() || !r.SkipSized()) return false;  // name, value
  }
  uint64_t children = 0;
  if (!r.Var(&children)) return false;
  for (uint64_t i = 0; i < children; ++i) {
    if (!r.SkipSized() || !SkipMetadataElement(r, depth + 1)) return false;
  }
  return true;
}

bool SkipMetadata(Reader& r) {
  uint64_t attributes = 0;
  if (!r.Var(&attributes)) return false;
  for (uint64_t i = 0; i < attributes; ++i) {
    uint64_t id = 0;
    if (!r.Var(&id) || !SkipMetadataElement(r, 0)) return false;
  }
  return SkipMetadataElement(r, 0);  // the file's own
}

}  // namespace

absl::StatusOr<DracoDeclaredCounts> ReadDracoDeclaredCounts(std::string_view bytes) {
  if (bytes.size() < 5 || std::memcmp(bytes.data(), "DRACO", 5) != 0) {
    return absl::InvalidArgumentError("not a Draco bitstream (no DRACO magic)");
  }
  const absl::Status truncated = absl::InvalidArgumentError("truncated Draco header");
  Reader r(bytes.substr(5));
  uint8_t major = 0, minor = 0, type = 0, method = 0;
  uint16_t flags = 0;
  if (!r.U8(&major) || !r.U8(&minor) || !r.U8(&type) || !r.U8(&method) || !r.U16(&flags)) {
    return truncated;
  }
  if (major != 2 || minor != 2) {
    return absl::InvalidArgumentError(absl::StrCat("Draco bitstream version ", int{major}, ".",
                                                   int{minor}, ", only version 2.2 is read"));
  }
  if (type != kTriangularMesh) {
    return absl::InvalidArgumentError(
        absl::StrCat("Draco geometry type ", int{type}, ", not a triangular mesh (type 1)"));
  }
  if ((flags & kMetadataFlag) != 0 && !SkipMetadata(r)) {
    return absl::InvalidArgumentError("truncated or too deeply nested Draco metadata");
  }
  DracoDeclaredCounts counts;
  if (method == kSequential) {
    if (!r.Var(&counts.faces) || !r.Var(&counts.points)) return truncated;
    return counts;
  }
  if (method == kEdgebreaker) {
    uint8_t traversal = 0;
    if (!r.U8(&traversal) || !r.Var(&counts.points) || !r.Var(&counts.faces)) return truncated;
    return counts;
  }
  return absl::InvalidArgumentError(absl::StrCat("Draco connectivity method ", int{method},
                                                 ", neither sequential (0) nor edgebreaker (1)"));
}

absl::Status CheckDracoDeclaredCounts(std::string_view bytes) {
  constexpr uint64_t kMaxElementsPerByte = 256;
  constexpr uint64_t kMinElementBound = 1 << 16;
  const absl::StatusOr<DracoDeclaredCounts> counts = ReadDracoDeclaredCounts(bytes);
  if (!counts.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("not a Draco mesh (", counts.status().message(), ")"));
  }
  const uint64_t bound = kMaxElementsPerByte * bytes.size() + kMinElementBound;
  if (counts->faces > bound || counts->points > bound) {
    return absl::InvalidArgumentError(absl::StrCat("declares ", counts->faces, " faces and ",
                                                   counts->points, " points in ", bytes.size(),
                                                   " bytes, more than the data can hold"));
  }
  return absl::OkStatus();
}

}  // namespace gallop
