#include "storage/content_hash.h"

#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace gallop::storage {
namespace {

// FIPS 180-4 / NIST CAVS example vectors.
TEST(ContentHashTest, Sha256MatchesPublishedVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Message lengths around the 55/56/64-byte padding boundaries, fed in one piece and in chunks
// of every size 1..70: the digest must not depend on how the bytes arrive.
TEST(ContentHashTest, Sha256IsIndependentOfChunking) {
  for (size_t length : {55u, 56u, 63u, 64u, 65u, 119u, 120u, 200u}) {
    std::string message;
    for (size_t i = 0; i < length; ++i) message.push_back(static_cast<char>((i * 37 + 11) & 0xff));
    const std::string expected = Sha256Hex(message);
    for (size_t chunk = 1; chunk <= 70; ++chunk) {
      Sha256 sha;
      for (size_t pos = 0; pos < message.size(); pos += chunk) {
        sha.Update(std::string_view(message).substr(pos, chunk));
      }
      const auto digest = sha.Finish();
      std::string hex;
      for (uint8_t b : digest) {
        static constexpr char kDigits[] = "0123456789abcdef";
        hex.push_back(kDigits[b >> 4]);
        hex.push_back(kDigits[b & 0xf]);
      }
      EXPECT_EQ(hex, expected) << "length " << length << " chunk " << chunk;
    }
  }
}

TEST(ContentHashTest, ContentHashIsSha256OfLengthPrefixedFrames) {
  const std::vector<std::string> frames = {"ab", std::string("c\0d", 3)};
  std::string encoded;
  encoded += std::string("\x02\0\0\0\0\0\0\0", 8) + "ab";
  encoded += std::string("\x03\0\0\0\0\0\0\0", 8) + std::string("c\0d", 3);
  EXPECT_EQ(ContentHash(frames), Sha256Hex(encoded));

  ContentHasher hasher;
  for (const std::string& f : frames) hasher.AddFrame(f);
  EXPECT_EQ(hasher.Finish(), ContentHash(frames));
}

TEST(ContentHashTest, FrameBoundariesAndOrderArePartOfTheHash) {
  const std::string ab_c = ContentHash({"ab", "c"});
  EXPECT_NE(ab_c, ContentHash({"a", "bc"}));
  EXPECT_NE(ab_c, ContentHash({"c", "ab"}));
  EXPECT_NE(ab_c, ContentHash({"abc"}));
  EXPECT_EQ(ab_c, ContentHash({"ab", "c"}));
  EXPECT_EQ(ab_c.size(), 64u);
}

}  // namespace
}  // namespace gallop::storage
