#include "tests/test_support.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace gallop::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// The explanation a matcher gives for `value`, as a failing EXPECT_THAT would print it.
template <typename M, typename T>
std::string Explain(const M& matcher, const T& value) {
  ::testing::StringMatchResultListener listener;
  ::testing::ExplainMatchResult(matcher, value, &listener);
  return listener.str();
}

TEST(StatusMatchersTest, IsOkMatchesOkStatusesOnly) {
  EXPECT_THAT(absl::OkStatus(), IsOk());
  EXPECT_THAT(absl::StatusOr<int>(3), IsOk());
  EXPECT_THAT(absl::NotFoundError("gone"), Not(IsOk()));
  EXPECT_THAT(absl::StatusOr<int>(absl::DataLossError("torn")), Not(IsOk()));
  EXPECT_THAT(Explain(IsOk(), absl::DataLossError("torn page")), HasSubstr("torn page"));
}

TEST(StatusMatchersTest, StatusIsComparesTheCodeAndTheMessage) {
  const absl::Status s = absl::InvalidArgumentError("frame 3 has 5 faces, expected 6");
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(s, Not(StatusIs(absl::StatusCode::kNotFound)));
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("frame 3")));
  EXPECT_THAT(s, Not(StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("frame 4"))));
  EXPECT_THAT(s, Not(StatusIs(absl::StatusCode::kNotFound, HasSubstr("frame 3"))));
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument, "frame 3 has 5 faces, expected 6"));
  EXPECT_THAT(absl::StatusOr<int>(absl::NotFoundError("animation 9")),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("9")));
  EXPECT_THAT(absl::StatusOr<int>(1), StatusIs(absl::StatusCode::kOk));
}

TEST(StatusMatchersTest, DescriptionsNameTheExpectedCode) {
  EXPECT_THAT(::testing::DescribeMatcher<absl::Status>(StatusIs(absl::StatusCode::kDataLoss)),
              HasSubstr("DATA_LOSS"));
  EXPECT_THAT(::testing::DescribeMatcher<absl::Status>(
                  StatusIs(absl::StatusCode::kAborted, HasSubstr("retry"))),
              HasSubstr("ABORTED and a message that has substring \"retry\""));
}

TEST(MakeGraphTest, EdgesAreNormalisedSortedAndDeduplicated) {
  const Graph g = MakeGraph(4, {{2, 1}, {0, 3}, {1, 2}, {0, 1}}, "rd");
  EXPECT_EQ(g.num_nodes(), 4);
  EXPECT_EQ(g.edges, (std::vector<std::pair<int32_t, int32_t>>{{0, 1}, {0, 3}, {1, 2}}));
  EXPECT_EQ(g.kinds, (std::vector<NodeKind>{NodeKind::kRigid, NodeKind::kDeformed, NodeKind::kRigid,
                                            NodeKind::kRigid}));
  EXPECT_EQ(g.sizes, (std::vector<int32_t>{1, 1, 1, 1}));
}

}  // namespace
}  // namespace gallop::testing
