#include "core/coding.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace gallop {
namespace {

TEST(CodingTest, FixedWidthValuesAreWrittenLeastSignificantByteFirst) {
  std::string out;
  PutFixed32(&out, 0x04030201u);
  PutFixed64(&out, 0x0807060504030201u);
  EXPECT_EQ(out, std::string_view("\x01\x02\x03\x04\x01\x02\x03\x04\x05\x06\x07\x08", 12));
  std::string one;
  PutDouble(&one, 1.0);  // binary64 1.0 is 0x3FF0000000000000
  EXPECT_EQ(one, std::string_view("\x00\x00\x00\x00\x00\x00\xF0\x3F", 8));
}

TEST(CodingTest, Fixed32RoundTripsEdgeValues) {
  const std::vector<uint32_t> values = {
      0,     1,           0x7F,        0x80,        0xFF,
      0x100, 0x7FFFFFFFu, 0x80000000u, 0xDEADBEEFu, std::numeric_limits<uint32_t>::max()};
  std::string out;
  for (uint32_t v : values) PutFixed32(&out, v);
  ASSERT_EQ(out.size(), 4 * values.size());
  std::string_view in = out;
  for (uint32_t v : values) {
    uint32_t read = 0;
    ASSERT_TRUE(GetFixed32(&in, &read));
    EXPECT_EQ(read, v);
  }
  EXPECT_TRUE(in.empty());
}

TEST(CodingTest, Fixed64RoundTripsEdgeValues) {
  std::vector<uint64_t> values = {0,
                                  1,
                                  0xFF,
                                  0xFFFFFFFFu,
                                  0x100000000u,
                                  0x0123456789ABCDEFu,
                                  std::numeric_limits<uint64_t>::max()};
  for (int shift = 0; shift < 64; shift += 7) values.push_back(uint64_t{1} << shift);
  std::string out;
  for (uint64_t v : values) PutFixed64(&out, v);
  std::string_view in = out;
  for (uint64_t v : values) {
    uint64_t read = 0;
    ASSERT_TRUE(GetFixed64(&in, &read));
    EXPECT_EQ(read, v);
  }
  EXPECT_TRUE(in.empty());
}

TEST(CodingTest, DoublesRoundTripBitForBit) {
  const std::vector<double> values = {0.0,
                                      -0.0,
                                      1.0,
                                      -2.5,
                                      3.141592653589793,
                                      std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::max(),
                                      std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity()};
  for (double v : values) {
    std::string out;
    PutDouble(&out, v);
    ASSERT_EQ(out.size(), 8u);
    const double read = DecodeDouble(out.data());
    EXPECT_EQ(std::bit_cast<uint64_t>(read), std::bit_cast<uint64_t>(v)) << v;
  }
  std::string nan;
  PutDouble(&nan, std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(std::isnan(DecodeDouble(nan.data())));
}

TEST(CodingTest, ShortInputIsRefusedAndLeftUntouched) {
  const std::string three("\x01\x02\x03", 3);
  std::string_view in = three;
  uint32_t v32 = 7;
  EXPECT_FALSE(GetFixed32(&in, &v32));
  EXPECT_EQ(in.size(), 3u);
  EXPECT_EQ(v32, 7u);

  const std::string seven(7, '\xFF');
  in = seven;
  uint64_t v64 = 7;
  EXPECT_FALSE(GetFixed64(&in, &v64));
  EXPECT_EQ(in.size(), 7u);
  EXPECT_EQ(v64, 7u);
}

TEST(CodingTest, HighBytesDecodeWithoutSignExtension) {
  const std::string bytes(8, '\xFF');
  EXPECT_EQ(DecodeFixed32(bytes.data()), 0xFFFFFFFFu);
  EXPECT_EQ(DecodeFixed64(bytes.data()), std::numeric_limits<uint64_t>::max());
}

}  // namespace
}  // namespace gallop
