#include "server/motion_decorator.h"

namespace gallop::server {

grpc::Status MotionDecorator::Ingest(grpc::ServerContext* context,
                                     grpc::ServerReader<v1::IngestRequest>* reader,
                                     v1::IngestResponse* response) {
  return Around(context, "Ingest",
                [&](v1::Motion::Service* s) { return s->Ingest(context, reader, response); });
}

grpc::Status MotionDecorator::Query(grpc::ServerContext* context,
                                    grpc::ServerReader<v1::QueryRequest>* reader,
                                    v1::QueryResponse* response) {
  return Around(context, "Query",
                [&](v1::Motion::Service* s) { return s->Query(context, reader, response); });
}

grpc::Status MotionDecorator::Compare(grpc::ServerContext* context,
                                      const v1::CompareRequest* request,
                                      v1::CompareResponse* response) {
  return Around(context, "Compare",
                [&](v1::Motion::Service* s) { return s->Compare(context, request, response); });
}

grpc::Status MotionDecorator::GetAnimation(grpc::ServerContext* context,
                                           const v1::GetAnimationRequest* request,
                                           v1::Animation* response) {
  return Around(context, "GetAnimation", [&](v1::Motion::Service* s) {
    return s->GetAnimation(context, request, response);
  });
}

grpc::Status MotionDecorator::ListAnimations(grpc::ServerContext* context,
                                             const v1::ListAnimationsRequest* request,
                                             v1::ListAnimationsResponse* response) {
  return Around(context, "ListAnimations", [&](v1::Motion::Service* s) {
    return s->ListAnimations(context, request, response);
  });
}

grpc::Status MotionDecorator::DeleteAnimation(grpc::ServerContext* context,
                                              const v1::DeleteAnimationRequest* request,
                                              v1::DeleteAnimationResponse* response) {
  return Around(context, "DeleteAnimation", [&](v1::Motion::Service* s) {
    return s->DeleteAnimation(context, request, response);
  });
}

grpc::Status MotionDecorator::UpdateAnimation(grpc::ServerContext* context,
                                              const v1::UpdateAnimationRequest* request,
                                              v1::Animation* response) {
  return Around(context, "UpdateAnimation", [&](v1::Motion::Service* s) {
    return s->UpdateAnimation(context, request, response);
  });
}

grpc::Status MotionDecorator::GetAnalysis(grpc::ServerContext* context,
                                          const v1::GetAnalysisRequest* request,
                                          v1::Analysis* response) {
  return Around(context, "GetAnalysis",
                [&](v1::Motion::Service* s) { return s->GetAnalysis(context, request, response); });
}

grpc::Status MotionDecorator::ExportAnimation(
    grpc::ServerContext* context, const v1::ExportAnimationRequest* request,
    grpc::ServerWriter<v1::ExportAnimationResponse>* writer) {
  return Around(context, "ExportAnimation", [&](v1::Motion::Service* s) {
    return s->ExportAnimation(context, request, writer);
  });
}

grpc::Status MotionDecorator::TrainModel(grpc::ServerContext* context,
                                         const v1::TrainModelRequest* request,
                                         grpc::ServerWriter<v1::TrainModelProgress>* writer) {
  return Around(context, "TrainModel",
                [&](v1::Motion::Service* s) { return s->TrainModel(context, request, writer); });
}

grpc::Status MotionDecorator::GetModel(grpc::ServerContext* context,
                                       const v1::GetModelRequest* request, v1::Model* response) {
  return Around(context, "GetModel",
                [&](v1::Motion::Service* s) { return s->GetModel(context, request, response); });
}

}  // namespace gallop::server
