#include "storage/blob_codec.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/test_support.h"

namespace gallop::storage {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

TEST(BlobCodecTest, IntListRoundTripsIncludingExtremes) {
  const std::vector<int32_t> values = {
      0, 1, 127, 128, 300, 16383, 16384, std::numeric_limits<int32_t>::max(), 5};
  auto decoded = DecodeIntList(EncodeIntList(values), "test");
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(*decoded, values);

  auto empty = DecodeIntList(EncodeIntList({}), "test");
  ASSERT_THAT(empty, IsOk());
  EXPECT_TRUE(empty->empty());
}

TEST(BlobCodecTest, DoubleMatrixRoundTripsBitForBit) {
  const std::vector<double> values = {0.0, 1.0 / 3, -0.0, 1e-300, 0.1 + 0.2, 1.0};
  const std::string blob = EncodeDoubleMatrix(2, 3, values);
  EXPECT_EQ(blob.size(), 3u + 8 * values.size());  // version, rows, cols, raw values
  auto decoded = DecodeDoubleMatrix(blob, "histograms");
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(decoded->rows, 2);
  EXPECT_EQ(decoded->cols, 3);
  ASSERT_EQ(decoded->values.size(), values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(std::signbit(decoded->values[i]), std::signbit(values[i])) << i;
    EXPECT_EQ(decoded->values[i], values[i]) << i;
  }
  for (size_t cut = 0; cut < blob.size(); ++cut) {
    EXPECT_EQ(DecodeDoubleMatrix(blob.substr(0, cut), "histograms").status().code(),
              absl::StatusCode::kDataLoss)
        << cut;
  }
  EXPECT_EQ(DecodeDoubleMatrix(blob + "x", "histograms").status().code(),
            absl::StatusCode::kDataLoss);
}

TEST(BlobCodecTest, AscendingListStoresGapsCompactly) {
  std::vector<int32_t> values;
  for (int32_t v = 100000; v < 101000; v += 2) values.push_back(v);
  const std::string blob = EncodeAscendingList(values);
  // Version, a 2-byte count, a 3-byte first value, then one byte per gap.
  EXPECT_EQ(blob.size(), 1u + 2u + 3u + (values.size() - 1));
  auto decoded = DecodeAscendingList(blob, "test");
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(*decoded, values);
}

TEST(BlobCodecTest, GraphRoundTrips) {
  Graph g;
  g.kinds = {NodeKind::kDeformed, NodeKind::kDeformed, NodeKind::kRigid, NodeKind::kRigid};
  g.sizes = {10, 0, 400, 3};
  g.edges = {{0, 2}, {0, 3}, {1, 2}, {2, 3}};
  const std::vector<int32_t> active = {4, 9};
  auto decoded = DecodeGraph(EncodeGraph(g, active), "test");
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(decoded->graph, g);
  EXPECT_EQ(decoded->active_segments, active);

  auto empty = DecodeGraph(EncodeGraph(Graph{}, {}), "test");
  ASSERT_THAT(empty, IsOk());
  EXPECT_EQ(empty->graph, Graph{});
}

TEST(BlobCodecTest, EveryTruncationIsDataLossNamingTheBlob) {
  Graph g;
  g.kinds = {NodeKind::kRigid, NodeKind::kDeformed};
  g.sizes = {1000, 2};
  g.edges = {{0, 1}};
  const std::string graph_blob = EncodeGraph(g, {3});
  const std::string list_blob = EncodeIntList({1, 1000, 100000});
  for (size_t n = 0; n < graph_blob.size(); ++n) {
    auto decoded = DecodeGraph(graph_blob.substr(0, n), "animation 7 key frame 2 graph");
    EXPECT_THAT(decoded,
                StatusIs(absl::StatusCode::kDataLoss, HasSubstr("animation 7 key frame 2 graph")))
        << "prefix " << n;
  }
  for (size_t n = 0; n < list_blob.size(); ++n) {
    EXPECT_EQ(DecodeIntList(list_blob.substr(0, n), "x").status().code(),
              absl::StatusCode::kDataLoss)
        << "prefix " << n;
  }
}

TEST(BlobCodecTest, MalformedBlobsAreDataLoss) {
  enum Kind { kIntList, kAscending, kGraph };
  struct Case {
    const char* name;
    std::string blob;
    Kind kind;
  };
  const Case cases[] = {
      {"unknown version", std::string("\x02\x00", 2), kIntList},
      {"trailing bytes", EncodeIntList({1}) + "x", kIntList},
      {"value above int32", std::string("\x01\x01\xff\xff\xff\xff\x0f", 7), kIntList},
      {"count larger than the blob", std::string("\x01\x7f\x01", 3), kIntList},
      {"zero gap in ascending list", std::string("\x01\x02\x05\x00", 4), kAscending},
      // One node, an edge (0, 1): v out of range.
      {"edge out of range", std::string("\x01\x00\x01\x00\x01\x01\x00\x01", 8), kGraph},
      // Two nodes, edges (0, 1) twice: not strictly sorted.
      {"repeated edge", std::string("\x01\x00\x02\x00\x00\x01\x01\x02\x00\x01\x00\x01", 12),
       kGraph},
      {"unknown node kind", std::string("\x01\x00\x01\x07\x01\x00", 6), kGraph},
  };
  for (const Case& c : cases) {
    const absl::Status status = c.kind == kGraph       ? DecodeGraph(c.blob, "x").status()
                                : c.kind == kAscending ? DecodeAscendingList(c.blob, "x").status()
                                                       : DecodeIntList(c.blob, "x").status();
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kDataLoss)) << c.name << ": " << status;
  }
}

// Inputs that decoded to wrong values: a gap of 2^64 - 1 wrapped 5 + gap around to 4 (a
// descending list), and a tenth varint byte of 2 lost its bit in the shift (read as 0).
TEST(BlobCodecTest, VarintsBeyondTheirRangeAreDataLossNamingTheProblem) {
  const std::string wrapping_gap =
      std::string("\x01\x02\x05", 3) + std::string(9, '\xff') + std::string("\x01", 1);
  auto list = DecodeAscendingList(wrapping_gap, "footprint");
  ASSERT_THAT(list, StatusIs(absl::StatusCode::kDataLoss,
                             HasSubstr("footprint: gap 18446744073709551615 out of int32 range")));

  const std::string overlong =
      std::string("\x01\x01", 2) + std::string(9, '\x80') + std::string("\x02", 1);
  auto ints = DecodeIntList(overlong, "node map");
  ASSERT_THAT(ints, StatusIs(absl::StatusCode::kDataLoss,
                             HasSubstr("node map: varint longer than 64 bits at byte 12")));
}

}  // namespace
}  // namespace gallop::storage
