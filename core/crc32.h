// CRC-32 as zlib, PNG and gzip compute it (IEEE 802.3, reflected polynomial 0xEDB88320, initial
// value and final xor 0xFFFFFFFF): Crc32("123456789") == 0xCBF43926. Table-driven, one byte per
// step.
#ifndef GALLOP_CORE_CRC32_H_
#define GALLOP_CORE_CRC32_H_

#include <cstdint>
#include <string_view>

namespace gallop {

// The CRC-32 of `data`.
uint32_t Crc32(std::string_view data);

}  // namespace gallop

#endif  // GALLOP_CORE_CRC32_H_
