#include "core/status_util.h"

#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

TEST(StatusUtilTest, AnnotateKeepsTheCodeAndOk) {
  EXPECT_THAT(Annotate(absl::OkStatus(), "ctx"), IsOk());
  const absl::Status s = Annotate(absl::NotFoundError("animation 3 not found"), "export");
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kNotFound));
  EXPECT_EQ(s.message(), "export: animation 3 not found");
}

TEST(StatusUtilTest, AnnotationsNestOutermostFirst) {
  const absl::Status s =
      Annotate(Annotate(absl::DataLossError("truncated"), "model.bin"), "rank --model");
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kDataLoss));
  EXPECT_EQ(s.message(), "rank --model: model.bin: truncated");
}

TEST(StatusUtilTest, DetailsRideAlongAndSurviveAnnotation) {
  absl::Status s = absl::ResourceExhaustedError("frame 8: more than --max-frames = 8 frames");
  s = WithReason(s, "LIMIT_EXCEEDED");
  s = WithReasonMetadata(s, "flag", "--max-frames");
  s = WithReasonMetadata(s, "limit", "8");
  s = WithField(s, "frames");
  s = Annotate(s, "ingest");
  EXPECT_EQ(s.message(), "ingest: frame 8: more than --max-frames = 8 frames");
  EXPECT_EQ(StatusReason(s), "LIMIT_EXCEEDED");
  const std::vector<std::pair<std::string, std::string>> metadata = StatusReasonMetadata(s);
  ASSERT_EQ(metadata.size(), 2u);
  EXPECT_EQ(metadata[0], std::make_pair(std::string("flag"), std::string("--max-frames")));
  EXPECT_EQ(metadata[1], std::make_pair(std::string("limit"), std::string("8")));
  EXPECT_EQ(StatusFields(s), std::vector<std::string>{"frames"});
  // A newer reason replaces the old one; newlines cannot split an entry.
  s = WithReason(s, "OTHER");
  EXPECT_EQ(StatusReason(s), "OTHER");
  EXPECT_EQ(StatusFields(WithField(absl::InternalError("x"), "a\nb")),
            std::vector<std::string>{"a b"});
}

TEST(StatusUtilTest, OkStatusesAndPlainErrorsCarryNoDetails) {
  EXPECT_THAT(WithReason(absl::OkStatus(), "X"), IsOk());
  EXPECT_EQ(StatusReason(WithReason(absl::OkStatus(), "X")), std::nullopt);
  EXPECT_EQ(StatusReason(absl::NotFoundError("gone")), std::nullopt);
  EXPECT_TRUE(StatusFields(absl::NotFoundError("gone")).empty());
  EXPECT_TRUE(StatusReasonMetadata(absl::NotFoundError("gone")).empty());
}

}  // namespace
}  // namespace gallop
