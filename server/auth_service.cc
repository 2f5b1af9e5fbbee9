#include "server/auth_service.h"

#include "absl/status/statusor.h"
#include "server/grpc_status.h"
#include "spdlog/spdlog.h"

namespace gallop::server {
namespace {

thread_local const std::string* current_caller = nullptr;

// Sets CurrentCallerName() for the lifetime of the object; `name` must outlive it.
class ScopedCaller {
 public:
  explicit ScopedCaller(const std::string* name) : previous_(current_caller) {
    current_caller = name;
  }
  ~ScopedCaller() { current_caller = previous_; }
  ScopedCaller(const ScopedCaller&) = delete;
  ScopedCaller& operator=(const ScopedCaller&) = delete;

 private:
  const std::string* previous_;
};

}  // namespace

absl::string_view CurrentCallerName() {
  return current_caller == nullptr ? absl::string_view("-") : absl::string_view(*current_caller);
}

grpc::Status AuthorizingService::Around(grpc::ServerContext* context, const char* rpc, Call call) {
  const absl::StatusOr<Caller> caller = authenticator_->Authorize(*context, rpc);
  if (!caller.ok()) {
    // The peer is all that identifies a caller without valid credentials.
    spdlog::warn("{} {} caller=? peer={}: {}", rpc,
                 absl::StatusCodeToString(caller.status().code()), context->peer(),
                 std::string(caller.status().message()));
    return ToGrpcStatus(caller.status());
  }
  const ScopedCaller scope(&caller->name);
  return call(inner_);
}

}  // namespace gallop::server
