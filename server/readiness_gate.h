// gallop.v1.Motion while gallopd starts: the port opens at once, so health checks and load
// balancers see the server (NOT_SERVING) while it re-analyses stored animations and loads its
// model, which can take minutes on a large database. Until Open() every rpc answers UNAVAILABLE
// with the reason STARTING, naming what the server is doing; from Open() on every call goes,
// untouched, to the service given. An rpc added to the proto but not here answers
// UNIMPLEMENTED (the generated base class).
#ifndef GALLOP_SERVER_READINESS_GATE_H_
#define GALLOP_SERVER_READINESS_GATE_H_

#include <atomic>
#include <string>

#include "absl/synchronization/mutex.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::server {

class ReadinessGate final : public v1::Motion::Service {
 public:
  ReadinessGate() = default;

  // What the server is doing, quoted in the refusals until Open(); e.g. "re-analysing stored
  // animations (120 of 5000)". Thread-safe.
  void SetStage(std::string stage);
  // From now on every call goes to `inner`, which must outlive the gate's server.
  void Open(v1::Motion::Service* inner);

  grpc::Status Ingest(grpc::ServerContext* context, grpc::ServerReader<v1::IngestRequest>* reader,
                      v1::IngestResponse* response) override;
  grpc::Status Query(grpc::ServerContext* context, grpc::ServerReader<v1::QueryRequest>* reader,
                     v1::QueryResponse* response) override;
  grpc::Status Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                       v1::CompareResponse* response) override;
  grpc::Status GetAnimation(grpc::ServerContext* context, const v1::GetAnimationRequest* request,
                            v1::Animation* response) override;
  grpc::Status ListAnimations(grpc::ServerContext* context,
                              const v1::ListAnimationsRequest* request,
                              v1::ListAnimationsResponse* response) override;
  grpc::Status DeleteAnimation(grpc::ServerContext* context,
                               const v1::DeleteAnimationRequest* request,
                               v1::DeleteAnimationResponse* response) override;
  grpc::Status GetAnalysis(grpc::ServerContext* context, const v1::GetAnalysisRequest* request,
                           v1::Analysis* response) override;
  grpc::Status ExportAnimation(grpc::ServerContext* context,
                               const v1::ExportAnimationRequest* request,
                               grpc::ServerWriter<v1::ExportAnimationResponse>* writer) override;
  grpc::Status TrainModel(grpc::ServerContext* context, const v1::TrainModelRequest* request,
                          grpc::ServerWriter<v1::TrainModelProgress>* writer) override;
  grpc::Status GetModel(grpc::ServerContext* context, const v1::GetModelRequest* request,
                        v1::Model* response) override;

 private:
  // UNAVAILABLE (reason STARTING) before Open(), else `forward()`.
  template <typename Forward>
  grpc::Status Pass(Forward forward);

  std::atomic<v1::Motion::Service*> inner_{nullptr};
  mutable absl::Mutex mutex_;
  std::string stage_ ABSL_GUARDED_BY(mutex_) = "starting";
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_READINESS_GATE_H_
