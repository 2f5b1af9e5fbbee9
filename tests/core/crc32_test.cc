#include "core/crc32.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace gallop {
namespace {

struct CrcVector {
  std::string data;
  uint32_t crc;
};

// Published CRC-32 check values; zlib.crc32 gives the same for each.
TEST(Crc32Test, MatchesTheStandardCheckValues) {
  std::string all_bytes;
  for (int b = 0; b < 256; ++b) all_bytes.push_back(static_cast<char>(b));
  const CrcVector vectors[] = {
      {"", 0x00000000u},
      {"a", 0xE8B7BE43u},
      {"123456789", 0xCBF43926u},
      {"The quick brown fox jumps over the lazy dog", 0x414FA339u},
      {std::string(32, '\0'), 0x190A55ADu},
      {all_bytes, 0x29058C73u},
  };
  for (const CrcVector& v : vectors) {
    EXPECT_EQ(Crc32(v.data), v.crc) << "input of " << v.data.size() << " bytes";
  }
}

TEST(Crc32Test, EveryFlippedBitChangesTheChecksum) {
  const std::string data = "GLPMODEL\x01\x00\x00\x00 a model blob";
  const uint32_t crc = Crc32(data);
  for (size_t i = 0; i < data.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string flipped = data;
      flipped[i] = static_cast<char>(flipped[i] ^ (1 << bit));
      EXPECT_NE(Crc32(flipped), crc) << "byte " << i << " bit " << bit;
    }
  }
}

}  // namespace
}  // namespace gallop
