// DracoFrameDecoder: the frame-by-frame decode of an upload agrees with the batch decode, reports
// a fault at the frame that holds it, and never sizes memory by a count the input wrote.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/io/draco_frames.h"
#include "tests/core/io/test_meshes.h"

namespace gallop {
namespace {

using ::gallop::testing::WavyGrid;
using ::testing::HasSubstr;

TEST(DracoFrameDecoderTest, FrameByFrameGivesTheBatchDecodeBitForBit) {
  const DeformingMesh mesh = WavyGrid(6, 5, 7);
  const std::vector<std::string> frames = *EncodeDracoFrames(mesh);
  DracoFrameDecoder decoder("upload");
  for (const std::string& f : frames) ASSERT_TRUE(decoder.Add(f).ok());
  EXPECT_EQ(decoder.frames(), 7);
  EXPECT_EQ(decoder.num_vertices(), mesh.num_vertices());
  EXPECT_EQ(decoder.num_triangles(), mesh.num_triangles());
  EXPECT_EQ(decoder.bytes_per_frame(), 12 * mesh.num_vertices());
  const absl::StatusOr<DeformingMesh> streamed = decoder.Finish();
  ASSERT_TRUE(streamed.ok()) << streamed.status();
  const DeformingMesh batch = *DecodeDracoFrames(frames, "upload");
  EXPECT_EQ(streamed->positions(), batch.positions());
  EXPECT_EQ(streamed->triangles(), batch.triangles());
  EXPECT_EQ(streamed->source(), "upload");
}

TEST(DracoFrameDecoderTest, AFaultIsReportedAtItsFrameAndStopsTheDecoder) {
  const std::vector<std::string> frames = *EncodeDracoFrames(WavyGrid(6, 5, 4));
  const std::vector<std::string> other = *EncodeDracoFrames(WavyGrid(5, 5, 2));
  DracoFrameDecoder decoder("upload 'u'");
  ASSERT_TRUE(decoder.Add(frames[0]).ok());
  ASSERT_TRUE(decoder.Add(frames[1]).ok());
  const absl::Status wrong_mesh = decoder.Add(other[0]);
  EXPECT_EQ(wrong_mesh.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(wrong_mesh.message(), HasSubstr("upload 'u': frame 2"));
  EXPECT_EQ(decoder.Add(frames[2]).code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(decoder.frames(), 2);

  DracoFrameDecoder garbage("g");
  EXPECT_THAT(garbage.Add("not Draco").message(), HasSubstr("g: frame 0: not a Draco mesh"));
}

TEST(DracoFrameDecoderTest, TheVertexLimitIsCheckedAtFrameZero) {
  const DeformingMesh mesh = WavyGrid(6, 5, 2);
  const std::vector<std::string> frames = *EncodeDracoFrames(mesh);
  DracoFrameDecoder decoder("u", mesh.num_vertices() - 1, "--max-vertices");
  const absl::Status s = decoder.Add(frames[0]);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(s.message(), HasSubstr("u: frame 0 has 30 vertices, over the limit of 29 "
                                     "(--max-vertices)"));
}

TEST(DracoFrameDecoderTest, OneFrameIsNotAnAnimation) {
  DracoFrameDecoder decoder("u");
  ASSERT_TRUE(decoder.Add(EncodeDracoFrames(WavyGrid())->front()).ok());
  EXPECT_EQ(decoder.Finish().status().code(), absl::StatusCode::kInvalidArgument);
  DracoFrameDecoder empty("e");
  EXPECT_THAT(empty.Finish().status().message(), HasSubstr("e: no frames"));
}

}  // namespace
}  // namespace gallop
