#include "client/command_status.h"

#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace gallop::client {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

TEST(CommandStatusTest, OkExitsZero) { EXPECT_EQ(ExitCodeFor(absl::OkStatus()), kExitOk); }

TEST(CommandStatusTest, InputErrorsExitOne) {
  EXPECT_EQ(ExitCodeFor(absl::NotFoundError("x.obj")), kExitInputError);
  EXPECT_EQ(ExitCodeFor(absl::InvalidArgumentError("x.pc2: truncated")), kExitInputError);
  EXPECT_EQ(ExitCodeFor(absl::OutOfRangeError("frame 3")), kExitInputError);
}

TEST(CommandStatusTest, MarkedUsageErrorsExitTwoAndKeepCodeAndMessage) {
  const absl::Status usage = UsageError("bad flag");
  EXPECT_THAT(usage, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_EQ(usage.message(), "bad flag");
  EXPECT_EQ(ExitCodeFor(usage), kExitUsageError);
  const absl::Status marked = AsUsageError(absl::OutOfRangeError("rest_frame = 99"));
  EXPECT_THAT(marked, StatusIs(absl::StatusCode::kOutOfRange));
  EXPECT_EQ(marked.message(), "rest_frame = 99");
  EXPECT_EQ(ExitCodeFor(marked), kExitUsageError);
}

TEST(CommandStatusTest, MarkingOkLeavesItOk) {
  EXPECT_THAT(AsUsageError(absl::OkStatus()), IsOk());
}

}  // namespace
}  // namespace gallop::client
