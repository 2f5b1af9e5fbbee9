// DracoFrameDecoder: the frame-by-frame decode of an upload agrees with the batch decode, reports
// a fault at the frame that holds it, and never sizes memory by a count the input wrote.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/io/draco_frames.h"
#include "core/io/draco_header.h"
#include "tests/core/io/test_meshes.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::gallop::testing::WavyGrid;
using ::testing::HasSubstr;

TEST(DracoFrameDecoderTest, FrameByFrameGivesTheBatchDecodeBitForBit) {
  const DeformingMesh mesh = WavyGrid(6, 5, 7);
  const std::vector<std::string> frames = *EncodeDracoFrames(mesh);
  DracoFrameDecoder decoder("upload");
  for (const std::string& f : frames) ASSERT_THAT(decoder.Add(f), IsOk());
  EXPECT_EQ(decoder.frames(), 7);
  EXPECT_EQ(decoder.num_vertices(), mesh.num_vertices());
  EXPECT_EQ(decoder.num_triangles(), mesh.num_triangles());
  EXPECT_EQ(decoder.bytes_per_frame(), 12 * mesh.num_vertices());
  const absl::StatusOr<DeformingMesh> streamed = decoder.Finish();
  ASSERT_THAT(streamed, IsOk());
  const DeformingMesh batch = *DecodeDracoFrames(frames, "upload");
  EXPECT_EQ(streamed->positions(), batch.positions());
  EXPECT_EQ(streamed->triangles(), batch.triangles());
  EXPECT_EQ(streamed->source(), "upload");
}

TEST(DracoFrameDecoderTest, AFaultIsReportedAtItsFrameAndStopsTheDecoder) {
  const std::vector<std::string> frames = *EncodeDracoFrames(WavyGrid(6, 5, 4));
  const std::vector<std::string> other = *EncodeDracoFrames(WavyGrid(5, 5, 2));
  DracoFrameDecoder decoder("upload 'u'");
  ASSERT_THAT(decoder.Add(frames[0]), IsOk());
  ASSERT_THAT(decoder.Add(frames[1]), IsOk());
  const absl::Status wrong_mesh = decoder.Add(other[0]);
  EXPECT_THAT(wrong_mesh, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(wrong_mesh.message(), HasSubstr("upload 'u': frame 2"));
  EXPECT_THAT(decoder.Add(frames[2]), StatusIs(absl::StatusCode::kFailedPrecondition));
  EXPECT_EQ(decoder.frames(), 2);

  DracoFrameDecoder garbage("g");
  EXPECT_THAT(garbage.Add("not Draco").message(), HasSubstr("g: frame 0: not a Draco mesh"));
}

TEST(DracoFrameDecoderTest, TheVertexLimitIsCheckedAtFrameZero) {
  const DeformingMesh mesh = WavyGrid(6, 5, 2);
  const std::vector<std::string> frames = *EncodeDracoFrames(mesh);
  DracoFrameDecoder decoder("u", mesh.num_vertices() - 1, "--max-vertices");
  const absl::Status s = decoder.Add(frames[0]);
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kResourceExhausted));
  // Refused from the header's count, before Draco decoded the frame.
  EXPECT_THAT(s.message(), HasSubstr("u: frame 0 declares 30 points, over the limit of 29 vertices "
                                     "(--max-vertices)"));
}

TEST(DracoFrameDecoderTest, OneFrameIsNotAnAnimation) {
  DracoFrameDecoder decoder("u");
  ASSERT_THAT(decoder.Add(EncodeDracoFrames(WavyGrid())->front()), IsOk());
  EXPECT_THAT(decoder.Finish(), StatusIs(absl::StatusCode::kInvalidArgument));
  DracoFrameDecoder empty("e");
  EXPECT_THAT(empty.Finish().status().message(), HasSubstr("e: no frames"));
}

TEST(DracoFrameDecoderTest, DeclaredCountsAreReadFromBothCodecsHeaders) {
  const DeformingMesh mesh = WavyGrid(6, 5, 2);
  for (const DracoMethod method : {DracoMethod::kSequential, DracoMethod::kEdgebreaker}) {
    const std::string frame = EncodeDracoFrames(mesh, {.method = method})->front();
    const absl::StatusOr<DracoDeclaredCounts> counts = ReadDracoDeclaredCounts(frame);
    ASSERT_THAT(counts, IsOk());
    EXPECT_EQ(counts->faces, static_cast<uint64_t>(mesh.num_triangles()));
    EXPECT_EQ(counts->points, static_cast<uint64_t>(mesh.num_vertices()));
  }
}

TEST(DracoFrameDecoderTest, AHeaderWhoseCountsCannotBeReadSaysWhatItIs) {
  const struct {
    std::string bytes;
    const char* message;
  } cases[] = {
      {"not draco at all", "no DRACO magic"},
      {"DRACO", "truncated Draco header"},
      {std::string("DRACO\x01\x01\x01\x01\x01\x01", 11), "version 1.1, only version 2.2"},
      {std::string("DRACO\x02\x02\x00\x00\x00\x00\x05\x05", 13), "type 0, not a triangular"},
      {std::string("DRACO\x02\x02\x01\x07\x00\x00\x05\x05", 13), "connectivity method 7"},
      {std::string("DRACO\x02\x02\x01\x00\x00\x80\x03", 12), "Draco metadata"},
  };
  for (const auto& c : cases) {
    EXPECT_THAT(ReadDracoDeclaredCounts(c.bytes),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.message;
  }
}

// The older bitstream versions libdraco still decodes lay out their counts in ways the header
// reader does not follow, so such a frame would reach the decoder unchecked (the fuzzer found a
// 299-byte version 1.1 frame, now in its seed corpus, for which Draco reserves 4.5 GB). Every
// older version is refused before decoding.
TEST(DracoFrameDecoderTest, AnOlderBitstreamVersionIsRefusedUndecoded) {
  std::string frame("DRACO\x01\x01\x01\x01\x01\x01", 11);
  frame += std::string(64, '\x01');
  const absl::Status s = DecodeDracoFrames({frame, frame}, "u").status();
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument,
                          HasSubstr("u: frame 0: not a Draco mesh (Draco bitstream version 1.1")));
  DracoFrameDecoder decoder("v");
  EXPECT_THAT(decoder.Add(frame), StatusIs(absl::StatusCode::kInvalidArgument,
                                           HasSubstr("v: frame 0: not a Draco mesh")));
}

// An edgebreaker header without data that declares 260 million faces: Draco would size its
// corner table by it (3 GB) before finding the data missing.
std::string FrameDeclaringHugeCounts() {
  std::string frame("DRACO\x02\x02\x01\x01\x00\x00", 11);
  frame += '\0';    // standard traversal
  frame += '\x14';  // 20 encoded vertices
  for (uint64_t faces = 260'000'000; faces != 0; faces >>= 7) {
    frame += static_cast<char>((faces & 0x7F) | (faces >= 0x80 ? 0x80 : 0));
  }
  return frame;
}

TEST(DracoFrameDecoderTest, AHeaderDeclaringMoreThanItsBytesHoldIsRefusedUndecoded) {
  const std::string frame = FrameDeclaringHugeCounts();
  const absl::Status batch = DecodeDracoFrames({frame, frame}, "u").status();
  EXPECT_THAT(batch, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(batch.message(), HasSubstr("u: frame 0: declares 260000000 faces and 20 points"));
  DracoFrameDecoder decoder("v", 1000, "--max-vertices", 50'000'000, "--max-voxels");
  const absl::Status streamed = decoder.Add(frame);
  EXPECT_THAT(streamed, StatusIs(absl::StatusCode::kResourceExhausted));
  EXPECT_THAT(streamed.message(), HasSubstr("v: frame 0 declares 260000000 triangles, over the "
                                            "limit of 50000000 (--max-voxels)"));
}

}  // namespace
}  // namespace gallop
