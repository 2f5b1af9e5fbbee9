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

template <typename Handler>
grpc::Status AuthorizingService::Guard(grpc::ServerContext* context, const char* rpc,
                                       Handler handler) {
  const absl::StatusOr<Caller> caller = authenticator_->Authorize(*context, rpc);
  if (!caller.ok()) {
    // The peer is all that identifies a caller without valid credentials.
    spdlog::warn("{} {} caller=? peer={}: {}", rpc,
                 absl::StatusCodeToString(caller.status().code()), context->peer(),
                 std::string(caller.status().message()));
    return ToGrpcStatus(caller.status());
  }
  const ScopedCaller scope(&caller->name);
  return handler();
}

grpc::Status AuthorizingService::Ingest(grpc::ServerContext* context,
                                        grpc::ServerReader<v1::IngestRequest>* reader,
                                        v1::IngestResponse* response) {
  return Guard(context, "Ingest", [&] { return inner_->Ingest(context, reader, response); });
}

grpc::Status AuthorizingService::Query(grpc::ServerContext* context,
                                       grpc::ServerReader<v1::QueryRequest>* reader,
                                       v1::QueryResponse* response) {
  return Guard(context, "Query", [&] { return inner_->Query(context, reader, response); });
}

grpc::Status AuthorizingService::Compare(grpc::ServerContext* context,
                                         const v1::CompareRequest* request,
                                         v1::CompareResponse* response) {
  return Guard(context, "Compare", [&] { return inner_->Compare(context, request, response); });
}

grpc::Status AuthorizingService::GetAnimation(grpc::ServerContext* context,
                                              const v1::GetAnimationRequest* request,
                                              v1::Animation* response) {
  return Guard(context, "GetAnimation",
               [&] { return inner_->GetAnimation(context, request, response); });
}

grpc::Status AuthorizingService::ListAnimations(grpc::ServerContext* context,
                                                const v1::ListAnimationsRequest* request,
                                                v1::ListAnimationsResponse* response) {
  return Guard(context, "ListAnimations",
               [&] { return inner_->ListAnimations(context, request, response); });
}

grpc::Status AuthorizingService::DeleteAnimation(grpc::ServerContext* context,
                                                 const v1::DeleteAnimationRequest* request,
                                                 v1::DeleteAnimationResponse* response) {
  return Guard(context, "DeleteAnimation",
               [&] { return inner_->DeleteAnimation(context, request, response); });
}

grpc::Status AuthorizingService::GetAnalysis(grpc::ServerContext* context,
                                             const v1::GetAnalysisRequest* request,
                                             v1::Analysis* response) {
  return Guard(context, "GetAnalysis",
               [&] { return inner_->GetAnalysis(context, request, response); });
}

grpc::Status AuthorizingService::ExportAnimation(
    grpc::ServerContext* context, const v1::ExportAnimationRequest* request,
    grpc::ServerWriter<v1::ExportAnimationResponse>* writer) {
  return Guard(context, "ExportAnimation",
               [&] { return inner_->ExportAnimation(context, request, writer); });
}

grpc::Status AuthorizingService::TrainModel(grpc::ServerContext* context,
                                            const v1::TrainModelRequest* request,
                                            grpc::ServerWriter<v1::TrainModelProgress>* writer) {
  return Guard(context, "TrainModel", [&] { return inner_->TrainModel(context, request, writer); });
}

grpc::Status AuthorizingService::GetModel(grpc::ServerContext* context,
                                          const v1::GetModelRequest* request, v1::Model* response) {
  return Guard(context, "GetModel", [&] { return inner_->GetModel(context, request, response); });
}

}  // namespace gallop::server
