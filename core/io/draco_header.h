// The element counts a Draco mesh bitstream declares, read from its header without decoding
// it. Draco's decoder sizes its tables by these counts before it reads the data they describe
// (a 116-byte stream can ask for gigabytes), so an untrusted frame is checked against them
// first. Follows Draco's bitstream specification, version 2.2 (what libdraco 1.5 writes):
// header, optional metadata, then the sequential or edgebreaker connectivity header.
#ifndef GALLOP_CORE_IO_DRACO_HEADER_H_
#define GALLOP_CORE_IO_DRACO_HEADER_H_

#include <cstdint>
#include <optional>
#include <string_view>

namespace gallop {

struct DracoDeclaredCounts {
  uint64_t faces = 0;
  // Points (sequential) or encoded vertices (edgebreaker).
  uint64_t points = 0;
};

// The counts of a version 2.2 triangular-mesh bitstream; nullopt for anything else (another
// version, a point cloud, a truncated or malformed header), which the decoder then judges.
std::optional<DracoDeclaredCounts> ReadDracoDeclaredCounts(std::string_view bytes);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_DRACO_HEADER_H_
