#include "core/status_util.h"

#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::StatusIs;

TEST(StatusUtilTest, AnnotateKeepsTheCodeAndOk) {
  EXPECT_TRUE(Annotate(absl::OkStatus(), "ctx").ok());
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

}  // namespace
}  // namespace gallop
