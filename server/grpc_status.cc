#include "server/grpc_status.h"

#include <string>

#include "core/status_util.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace gallop::server {
namespace {

// The rich error model (google.rpc.Status) of a failed call, or "" when `status` carries no
// details: an ErrorInfo for its reason and metadata, a BadRequest for the fields at fault.
std::string ErrorDetails(const absl::Status& status, int code) {
  const std::optional<std::string> reason = StatusReason(status);
  const std::vector<std::string> fields = StatusFields(status);
  if (!reason && fields.empty()) return "";
  google::rpc::Status details;
  details.set_code(code);
  details.set_message(std::string(status.message()));
  if (reason) {
    google::rpc::ErrorInfo info;
    info.set_reason(*reason);
    info.set_domain(kErrorDomain);
    for (const auto& [key, value] : StatusReasonMetadata(status)) {
      (*info.mutable_metadata())[key] = value;
    }
    details.add_details()->PackFrom(info);
  }
  if (!fields.empty()) {
    google::rpc::BadRequest bad_request;
    for (const std::string& field : fields) {
      google::rpc::BadRequest::FieldViolation* v = bad_request.add_field_violations();
      v->set_field(field);
      v->set_description(std::string(status.message()));
    }
    details.add_details()->PackFrom(bad_request);
  }
  return details.SerializeAsString();
}

}  // namespace

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  const int code = static_cast<int>(status.code());
  // absl::StatusCode and grpc::StatusCode both number the canonical codes 0..16.
  const grpc::StatusCode grpc_code =
      code >= 1 && code <= 16 ? static_cast<grpc::StatusCode>(code) : grpc::StatusCode::UNKNOWN;
  return grpc::Status(grpc_code, std::string(status.message()),
                      ErrorDetails(status, static_cast<int>(grpc_code)));
}

}  // namespace gallop::server
