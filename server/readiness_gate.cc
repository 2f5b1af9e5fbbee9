#include "server/readiness_gate.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "core/status_util.h"
#include "server/grpc_status.h"

namespace gallop::server {

void ReadinessGate::SetStage(std::string stage) {
  absl::MutexLock lock(&mutex_);
  stage_ = std::move(stage);
}

void ReadinessGate::Open(v1::Motion::Service* inner) { inner_.store(inner); }

grpc::Status ReadinessGate::Around(grpc::ServerContext* /*context*/, const char* /*rpc*/,
                                   Call call) {
  if (v1::Motion::Service* inner = inner_.load(); inner != nullptr) return call(inner);
  std::string stage;
  {
    absl::MutexLock lock(&mutex_);
    stage = stage_;
  }
  return ToGrpcStatus(WithReason(
      absl::UnavailableError(absl::StrCat("gallopd is starting (", stage, "); retry shortly")),
      "STARTING"));
}

}  // namespace gallop::server
