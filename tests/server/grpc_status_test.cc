#include "server/grpc_status.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/status_util.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "tests/server/grpc_status_matchers.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;
using ::testing::Not;

TEST(GrpcStatusTest, OkStaysOk) { EXPECT_THAT(ToGrpcStatus(absl::OkStatus()), IsOk()); }

TEST(GrpcStatusTest, EveryCanonicalCodeKeepsItsNumberAndMessage) {
  for (int code = 1; code <= 16; ++code) {
    const absl::Status status(static_cast<absl::StatusCode>(code), "frame 12 has 5120 faces");
    const grpc::Status converted = ToGrpcStatus(status);
    EXPECT_EQ(static_cast<int>(converted.error_code()), code);
    EXPECT_EQ(converted.error_message(), "frame 12 has 5120 faces");
  }
}

TEST(GrpcStatusTest, NonCanonicalCodeBecomesUnknown) {
  const absl::Status status(static_cast<absl::StatusCode>(42), "odd");
  EXPECT_EQ(ToGrpcStatus(status).error_code(), grpc::StatusCode::UNKNOWN);
}

TEST(GrpcStatusTest, PlainErrorsCarryNoDetails) {
  EXPECT_TRUE(ToGrpcStatus(absl::NotFoundError("animation 3")).error_details().empty());
}

TEST(GrpcStatusTest, ReasonAndFieldsBecomeErrorInfoAndBadRequest) {
  absl::Status status = absl::InvalidArgumentError("top_k = 0 is outside [1, 10000]");
  status =
      WithField(WithReasonMetadata(WithReason(status, "INVALID_FIELD"), "field", "top_k"), "top_k");
  const grpc::Status converted = ToGrpcStatus(status);
  EXPECT_EQ(converted.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  google::rpc::Status details;
  ASSERT_TRUE(details.ParseFromString(converted.error_details()));
  EXPECT_EQ(details.code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(details.message(), "top_k = 0 is outside [1, 10000]");
  ASSERT_EQ(details.details_size(), 2);
  google::rpc::ErrorInfo info;
  ASSERT_TRUE(details.details(0).UnpackTo(&info));
  EXPECT_EQ(info.reason(), "INVALID_FIELD");
  EXPECT_EQ(info.domain(), kErrorDomain);
  EXPECT_EQ(info.metadata().at("field"), "top_k");
  google::rpc::BadRequest bad_request;
  ASSERT_TRUE(details.details(1).UnpackTo(&bad_request));
  ASSERT_EQ(bad_request.field_violations_size(), 1);
  EXPECT_EQ(bad_request.field_violations(0).field(), "top_k");
  EXPECT_EQ(bad_request.field_violations(0).description(), "top_k = 0 is outside [1, 10000]");
}

TEST(GrpcStatusMatchersTest, IsOkAndStatusIsReadTheCodeAndMessageOfAGrpcStatus) {
  EXPECT_THAT(grpc::Status::OK, IsOk());
  const grpc::Status denied(grpc::StatusCode::PERMISSION_DENIED, "'carol' has role reader");
  EXPECT_THAT(denied, Not(IsOk()));
  EXPECT_THAT(denied, StatusIs(absl::StatusCode::kPermissionDenied, HasSubstr("carol")));
  EXPECT_THAT(denied, Not(StatusIs(absl::StatusCode::kUnauthenticated)));
  // A failed ASSERT_THAT(status, IsOk()) names the code and the message.
  ::testing::StringMatchResultListener listener;
  EXPECT_FALSE(::testing::ExplainMatchResult(IsOk(), denied, &listener));
  EXPECT_THAT(listener.str(), HasSubstr("PERMISSION_DENIED: 'carol' has role reader"));
}

}  // namespace
}  // namespace gallop::server
