#include "server/ingest_stream.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/io/draco_frames.h"
#include "storage/content_hash.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// A square of two triangles (4 vertices) over `frames` frames, the corner moving.
std::vector<std::string> SquareFrames(int frames) {
  TriangleMatrix triangles(2, 3);
  triangles << 0, 1, 2, 0, 2, 3;
  std::vector<float> positions;
  for (int p = 0; p < frames; ++p) {
    const float z = 0.1f * p;
    const float square[] = {0, 0, 0, 1, 0, 0, 1, 1, z, 0, 1, 0};
    positions.insert(positions.end(), std::begin(square), std::end(square));
  }
  absl::StatusOr<DeformingMesh> mesh = DeformingMesh::Create(triangles, 4, positions);
  EXPECT_THAT(mesh, IsOk());
  absl::StatusOr<std::vector<std::string>> encoded = EncodeDracoFrames(*mesh);
  EXPECT_THAT(encoded, IsOk());
  return *encoded;
}

TEST(UploadAssemblerTest, HeaderThenFramesGivesTheUploadAndItsContentHash) {
  const std::vector<std::string> frames = SquareFrames(5);
  UploadLimits limits;
  UploadAssembler upload(limits);
  ASSERT_THAT(upload.AddHeader("upload 'square'"), IsOk());
  for (const std::string& f : frames) ASSERT_THAT(upload.AddFrame(f), IsOk());
  absl::StatusOr<Upload> done = std::move(upload).Finish();
  ASSERT_THAT(done, IsOk());
  EXPECT_EQ(done->frames, frames);
  EXPECT_EQ(done->content_hash, storage::ContentHash(frames));
  EXPECT_EQ(done->num_vertices, 4);
  EXPECT_EQ(done->num_triangles, 2);
  int64_t bytes = 0;
  for (const std::string& f : frames) bytes += static_cast<int64_t>(f.size());
  EXPECT_EQ(done->bytes, bytes);
}

TEST(UploadAssemblerTest, FramingErrorsNameTheMessage) {
  const std::vector<std::string> frames = SquareFrames(2);
  UploadLimits limits;
  {
    UploadAssembler upload(limits);
    const absl::Status s = upload.AddFrame(frames[0]);
    EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument));
    EXPECT_THAT(s.message(), HasSubstr("header missing or out of order: message 0 is a frame"));
  }
  {
    UploadAssembler upload(limits);
    ASSERT_THAT(upload.AddHeader("x"), IsOk());
    ASSERT_THAT(upload.AddFrame(frames[0]), IsOk());
    const absl::Status s = upload.AddHeader("x");
    EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument));
    EXPECT_THAT(s.message(), HasSubstr("message 2 is a header"));
  }
  {
    UploadAssembler upload(limits);
    ASSERT_THAT(upload.AddHeader("x"), IsOk());
    EXPECT_THAT(upload.EmptyMessage().message(), HasSubstr("message 1 carries neither"));
  }
  {
    UploadAssembler upload(limits);
    EXPECT_THAT(std::move(upload).Finish().status().message(), HasSubstr("without a header"));
  }
  {
    UploadAssembler upload(limits);
    ASSERT_THAT(upload.AddHeader("x"), IsOk());
    ASSERT_THAT(upload.AddFrame(frames[0]), IsOk());
    const absl::Status s = std::move(upload).Finish().status();
    EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument));
    EXPECT_THAT(s.message(), HasSubstr("1 frame(s)"));
  }
}

TEST(UploadAssemblerTest, UndecodableFrameZeroIsRefusedOnArrival) {
  UploadLimits limits;
  UploadAssembler upload(limits);
  ASSERT_THAT(upload.AddHeader("upload 'junk'"), IsOk());
  const absl::Status s = upload.AddFrame("not draco");
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(s.message(), HasSubstr("upload 'junk': frame 0"));
}

TEST(UploadAssemblerTest, EachLimitIsResourceExhaustedAtTheFrameThatCrossesIt) {
  const std::vector<std::string> frames = SquareFrames(6);
  const int64_t size0 = static_cast<int64_t>(frames[0].size());
  int64_t first_three = 0;
  for (int p = 0; p < 3; ++p) first_three += static_cast<int64_t>(frames[p].size());
  const auto with = [](auto edit) {
    UploadLimits limits;
    edit(limits);
    return limits;
  };
  const struct {
    UploadLimits limits;
    std::string flag;
    std::string frame;
  } cases[] = {
      {with([](UploadLimits& l) { l.max_frames = 4; }), "--max-frames", "frame 4"},
      {with([&](UploadLimits& l) { l.max_frame_bytes = size0 - 1; }), "--max-message-bytes",
       "frame 0"},
      {with([&](UploadLimits& l) { l.max_upload_bytes = first_three; }), "--max-upload-bytes",
       "frame 3"},
      {with([](UploadLimits& l) { l.max_vertices = 3; }), "--max-vertices",
       "frame 0 declares 4 points"},
      {with([](UploadLimits& l) { l.max_voxels = 9; }), "--max-voxels", "frame 4"},
  };
  for (const auto& c : cases) {
    UploadAssembler upload(c.limits);
    ASSERT_THAT(upload.AddHeader("x"), IsOk());
    absl::Status status;
    for (const std::string& f : frames) {
      status = upload.AddFrame(f);
      if (!status.ok()) break;
    }
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kResourceExhausted)) << c.flag;
    EXPECT_THAT(status.message(), HasSubstr(c.flag));
    EXPECT_THAT(status.message(), HasSubstr(c.frame));
  }
}

TEST(UploadAssemblerTest, EveryFrameIsDecodedOnArrivalAndTheUploadHoldsTheMesh) {
  const std::vector<std::string> frames = SquareFrames(5);
  UploadLimits limits;
  UploadAssembler upload(limits);
  ASSERT_THAT(upload.AddHeader("upload 'late fault'"), IsOk());
  for (int p = 0; p < 3; ++p) ASSERT_THAT(upload.AddFrame(frames[p]), IsOk());
  const absl::Status s = upload.AddFrame("not draco either");
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(s.message(), HasSubstr("upload 'late fault': frame 3"));

  UploadAssembler whole(limits);
  ASSERT_THAT(whole.AddHeader("w"), IsOk());
  for (const std::string& f : frames) ASSERT_THAT(whole.AddFrame(f), IsOk());
  absl::StatusOr<Upload> done = std::move(whole).Finish();
  ASSERT_THAT(done, IsOk());
  ASSERT_TRUE(done->mesh.has_value());
  EXPECT_EQ(done->mesh->positions(), DecodeDracoFrames(frames)->positions());
}

TEST(UploadAssemblerTest, TheSharedBudgetIsTakenPerFrameAndGivenBackAtTheEnd) {
  const std::vector<std::string> frames = SquareFrames(4);
  int64_t all = 0;
  for (const std::string& f : frames) all += static_cast<int64_t>(f.size()) + 4 * 12;
  UploadLimits limits;
  UploadBudget budget(all + all / 2);
  {
    UploadAssembler first(limits, &budget);
    ASSERT_THAT(first.AddHeader("first"), IsOk());
    for (const std::string& f : frames) ASSERT_THAT(first.AddFrame(f), IsOk());
    EXPECT_EQ(budget.used(), all);
    UploadAssembler second(limits, &budget);
    ASSERT_THAT(second.AddHeader("second"), IsOk());
    absl::Status status;
    for (const std::string& f : frames) {
      status = second.AddFrame(f);
      if (!status.ok()) break;
    }
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kResourceExhausted));
    EXPECT_THAT(status.message(), HasSubstr("--max-buffered-bytes"));
  }
  EXPECT_EQ(budget.used(), 0);
}

}  // namespace
}  // namespace gallop::server
