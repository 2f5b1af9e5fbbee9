// The base of services that wrap gallop.v1.Motion (the readiness gate, authentication): every
// rpc is handed to Around() with its name and a call that runs it on a given service, so a
// decorator states its rule once instead of once per rpc. An rpc added to the proto but not
// here answers UNIMPLEMENTED (the generated base class), never undecorated.
#ifndef GALLOP_SERVER_MOTION_DECORATOR_H_
#define GALLOP_SERVER_MOTION_DECORATOR_H_

#include "absl/functional/function_ref.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::server {

class MotionDecorator : public v1::Motion::Service {
 public:
  // Runs the rpc on a service: the call, untouched, with its context, request and response.
  using Call = absl::FunctionRef<grpc::Status(v1::Motion::Service*)>;

  grpc::Status Ingest(grpc::ServerContext* context, grpc::ServerReader<v1::IngestRequest>* reader,
                      v1::IngestResponse* response) final;
  grpc::Status Query(grpc::ServerContext* context, grpc::ServerReader<v1::QueryRequest>* reader,
                     v1::QueryResponse* response) final;
  grpc::Status Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                       v1::CompareResponse* response) final;
  grpc::Status GetAnimation(grpc::ServerContext* context, const v1::GetAnimationRequest* request,
                            v1::Animation* response) final;
  grpc::Status ListAnimations(grpc::ServerContext* context,
                              const v1::ListAnimationsRequest* request,
                              v1::ListAnimationsResponse* response) final;
  grpc::Status DeleteAnimation(grpc::ServerContext* context,
                               const v1::DeleteAnimationRequest* request,
                               v1::DeleteAnimationResponse* response) final;
  grpc::Status UpdateAnimation(grpc::ServerContext* context,
                               const v1::UpdateAnimationRequest* request,
                               v1::Animation* response) final;
  grpc::Status GetAnalysis(grpc::ServerContext* context, const v1::GetAnalysisRequest* request,
                           v1::Analysis* response) final;
  grpc::Status ExportAnimation(grpc::ServerContext* context,
                               const v1::ExportAnimationRequest* request,
                               grpc::ServerWriter<v1::ExportAnimationResponse>* writer) final;
  grpc::Status TrainModel(grpc::ServerContext* context, const v1::TrainModelRequest* request,
                          grpc::ServerWriter<v1::TrainModelProgress>* writer) final;
  grpc::Status GetModel(grpc::ServerContext* context, const v1::GetModelRequest* request,
                        v1::Model* response) final;

 protected:
  // What the decorator does with rpc `rpc` (its proto name, e.g. "Ingest"): refuse it with a
  // status of its own, or run `call` on the wrapped service and return what that returns.
  virtual grpc::Status Around(grpc::ServerContext* context, const char* rpc, Call call) = 0;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_MOTION_DECORATOR_H_
