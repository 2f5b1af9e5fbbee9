// How the fuzz targets read their input bytes, shared with the corpus generator so the seeds it
// writes are laid out as the targets expect. Also the check that makes a broken contract a
// finding: libFuzzer reports any abort as a crash, with the input that caused it.
#ifndef GALLOP_TESTS_FUZZ_FUZZ_INPUT_H_
#define GALLOP_TESTS_FUZZ_FUZZ_INPUT_H_

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/string_view.h"
#include "core/coding.h"
#include "core/crc32.h"

// Aborts (a libFuzzer finding) when `condition` is false; active in every build type.
#define GALLOP_FUZZ_CHECK(condition)                                                          \
  do {                                                                                        \
    if (!(condition)) {                                                                       \
      std::fprintf(stderr, "%s:%d: fuzz check failed: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                           \
    }                                                                                         \
  } while (0)

namespace gallop::fuzz {

inline absl::string_view AsText(const uint8_t* data, size_t size) {
  return absl::string_view(reinterpret_cast<const char*>(data), size);
}

// The Draco frames in `bytes`: it is cut before every occurrence of "DRACO" (the magic each
// Draco bitstream starts with), so concatenated .drc files split back into their frames; bytes
// before the first magic form a frame of their own.
inline std::vector<std::string> SplitDracoFrames(absl::string_view bytes) {
  constexpr absl::string_view kMagic = "DRACO";
  std::vector<std::string> frames;
  size_t start = 0;
  while (start < bytes.size()) {
    size_t next = bytes.find(kMagic, start + 1);
    if (next == absl::string_view::npos) next = bytes.size();
    frames.emplace_back(bytes.substr(start, next - start));
    start = next;
  }
  return frames;
}

// The upload stream messages: an op byte, then for a header or a frame a 2-byte little-endian
// length and that many bytes (fewer when the input ends first).
enum class UploadOp : uint8_t { kHeader = 0, kFrame = 1, kEmpty = 2, kEnd = 3 };

inline void AppendUploadMessage(UploadOp op, absl::string_view payload, std::string* out) {
  out->push_back(static_cast<char>(op));
  if (op != UploadOp::kHeader && op != UploadOp::kFrame) return;
  const size_t n = std::min<size_t>(payload.size(), 0xFFFF);
  out->push_back(static_cast<char>(n & 0xFF));
  out->push_back(static_cast<char>(n >> 8));
  out->append(payload.data(), n);
}

// The model target appends the blob's CRC-32 (core/crc32.h) to its input, so mutations reach
// every field after the checksum check instead of stopping at it.
inline std::string WithCrc32(absl::string_view data) {
  std::string out(data);
  PutFixed32(&out, Crc32(std::string_view(data.data(), data.size())));
  return out;
}

// The blob codec target's first input byte picks the decoder (modulo 4), the rest is the blob.
enum class BlobKind : uint8_t { kIntList = 0, kAscendingList = 1, kGraph = 2, kDoubleMatrix = 3 };

// The fixed OBJ under the PC2 target's input: 4 vertices, 2 triangles, so a valid PC2 has
// points = 4 and 32 + samples * 48 bytes.
inline constexpr char kPc2FuzzObj[] = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";

}  // namespace gallop::fuzz

#endif  // GALLOP_TESTS_FUZZ_FUZZ_INPUT_H_
