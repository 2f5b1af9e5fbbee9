// The one conversion from the absl::Status that core/, storage/ and the server's own code return
// to the grpc::Status a handler answers with. absl and gRPC share the canonical code names and
// numbers, so the code passes through unchanged and the message is kept verbatim. The details a
// status carries (core/status_util.h) become a google.rpc.Status with an ErrorInfo (domain
// kErrorDomain) and a BadRequest, in the call's grpc-status-details-bin trailer.
#ifndef GALLOP_SERVER_GRPC_STATUS_H_
#define GALLOP_SERVER_GRPC_STATUS_H_

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace gallop::server {

// ErrorInfo.domain of every reason gallopd gives.
inline constexpr char kErrorDomain[] = "gallop.v1";

// OK for OK; otherwise the same canonical code with status.message() and the status' details,
// if any. Codes outside the canonical range (never produced by absl) become UNKNOWN.
// Thread-safe, no allocation for OK.
grpc::Status ToGrpcStatus(const absl::Status& status);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_GRPC_STATUS_H_
