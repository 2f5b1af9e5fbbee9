// Lets the status matchers of tests/test_support.h (IsOk, StatusIs) read a grpc::Status, so a
// test of an RPC writes ASSERT_THAT(status, IsOk()) and a failure prints the code and the
// message. The code passes through by number (gRPC and absl share the canonical codes, as
// server/grpc_status.h relies on); StatusIs therefore takes an absl::StatusCode here too.
#ifndef GALLOP_TESTS_SERVER_GRPC_STATUS_MATCHERS_H_
#define GALLOP_TESTS_SERVER_GRPC_STATUS_MATCHERS_H_

#include <grpcpp/support/status.h>

#include "absl/status/status.h"
#include "tests/test_support.h"

namespace gallop::testing {

template <>
struct StatusReader<grpc::Status> {
  // A copy: grpc::Status holds no absl::Status to refer to.
  static absl::Status Read(const grpc::Status& status) {
    if (status.ok()) return absl::OkStatus();
    return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
  }
};

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_SERVER_GRPC_STATUS_MATCHERS_H_
