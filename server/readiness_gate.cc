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

template <typename Forward>
grpc::Status ReadinessGate::Pass(Forward forward) {
  if (inner_.load() != nullptr) return forward(inner_.load());
  std::string stage;
  {
    absl::MutexLock lock(&mutex_);
    stage = stage_;
  }
  return ToGrpcStatus(WithReason(
      absl::UnavailableError(absl::StrCat("gallopd is starting (", stage, "); retry shortly")),
      "STARTING"));
}

grpc::Status ReadinessGate::Ingest(grpc::ServerContext* context,
                                   grpc::ServerReader<v1::IngestRequest>* reader,
                                   v1::IngestResponse* response) {
  return Pass([&](v1::Motion::Service* s) { return s->Ingest(context, reader, response); });
}

grpc::Status ReadinessGate::Query(grpc::ServerContext* context,
                                  grpc::ServerReader<v1::QueryRequest>* reader,
                                  v1::QueryResponse* response) {
  return Pass([&](v1::Motion::Service* s) { return s->Query(context, reader, response); });
}

grpc::Status ReadinessGate::Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                                    v1::CompareResponse* response) {
  return Pass([&](v1::Motion::Service* s) { return s->Compare(context, request, response); });
}

grpc::Status ReadinessGate::GetAnimation(grpc::ServerContext* context,
                                         const v1::GetAnimationRequest* request,
                                         v1::Animation* response) {
  return Pass([&](v1::Motion::Service* s) { return s->GetAnimation(context, request, response); });
}

grpc::Status ReadinessGate::ListAnimations(grpc::ServerContext* context,
                                           const v1::ListAnimationsRequest* request,
                                           v1::ListAnimationsResponse* response) {
  return Pass(
      [&](v1::Motion::Service* s) { return s->ListAnimations(context, request, response); });
}

grpc::Status ReadinessGate::DeleteAnimation(grpc::ServerContext* context,
                                            const v1::DeleteAnimationRequest* request,
                                            v1::DeleteAnimationResponse* response) {
  return Pass(
      [&](v1::Motion::Service* s) { return s->DeleteAnimation(context, request, response); });
}

grpc::Status ReadinessGate::GetAnalysis(grpc::ServerContext* context,
                                        const v1::GetAnalysisRequest* request,
                                        v1::Analysis* response) {
  return Pass([&](v1::Motion::Service* s) { return s->GetAnalysis(context, request, response); });
}

grpc::Status ReadinessGate::ExportAnimation(
    grpc::ServerContext* context, const v1::ExportAnimationRequest* request,
    grpc::ServerWriter<v1::ExportAnimationResponse>* writer) {
  return Pass([&](v1::Motion::Service* s) { return s->ExportAnimation(context, request, writer); });
}

grpc::Status ReadinessGate::TrainModel(grpc::ServerContext* context,
                                       const v1::TrainModelRequest* request,
                                       grpc::ServerWriter<v1::TrainModelProgress>* writer) {
  return Pass([&](v1::Motion::Service* s) { return s->TrainModel(context, request, writer); });
}

grpc::Status ReadinessGate::GetModel(grpc::ServerContext* context,
                                     const v1::GetModelRequest* request, v1::Model* response) {
  return Pass([&](v1::Motion::Service* s) { return s->GetModel(context, request, response); });
}

}  // namespace gallop::server
