// The element counts a Draco mesh bitstream declares, read from its header without decoding
// it. Draco's decoder sizes its tables by these counts before it reads the data they describe
// (a 116-byte stream can ask for gigabytes), so an untrusted frame is checked against them
// first. Follows Draco's bitstream specification, version 2.2 (what libdraco 1.5 writes):
// header, optional metadata, then the sequential or edgebreaker connectivity header. Older
// bitstream versions lay their headers out differently and are refused rather than handed to
// the decoder unchecked.
#ifndef GALLOP_CORE_IO_DRACO_HEADER_H_
#define GALLOP_CORE_IO_DRACO_HEADER_H_

#include <cstdint>
#include <string_view>

#include "absl/status/statusor.h"

namespace gallop {

struct DracoDeclaredCounts {
  uint64_t faces = 0;
  // Points (sequential) or encoded vertices (edgebreaker).
  uint64_t points = 0;
};

// The counts of a version 2.2 triangular-mesh bitstream. InvalidArgument, with a message saying
// what the header is instead, for anything else: not a Draco stream, another bitstream version,
// a point cloud, an unknown connectivity method, a truncated header or metadata nested deeper
// than 32 levels. The message names no frame: the caller prefixes it.
absl::StatusOr<DracoDeclaredCounts> ReadDracoDeclaredCounts(std::string_view bytes);

// OK when `bytes` is a mesh bitstream ReadDracoDeclaredCounts() reads and its counts are ones
// its data can back: at most 256 faces and points per byte plus 65536 (Draco encodes a face of a
// real mesh in a few bits and a point in a few bytes, so this only refuses a header whose counts
// the data cannot hold). InvalidArgument otherwise: "not a Draco mesh (...)" or "declares F faces
// and P points in B bytes, more than the data can hold"; the caller prefixes the frame or field.
absl::Status CheckDracoDeclaredCounts(std::string_view bytes);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_DRACO_HEADER_H_
