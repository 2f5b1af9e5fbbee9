// gallop.v1.Motion behind authentication: every rpc first asks the Authenticator who calls and
// whether that caller's role allows the rpc, and only then hands the call, untouched, to the
// wrapped service. A refused call never reaches the wrapped handler, so nothing of its stream
// is read. An rpc added to the proto but not here answers UNIMPLEMENTED (the generated base
// class), never unchecked.
//
// A decorating service rather than a grpc::AuthMetadataProcessor (which plaintext servers do
// not run) or a server interceptor (which cannot end a call before its handler runs).
#ifndef GALLOP_SERVER_AUTH_SERVICE_H_
#define GALLOP_SERVER_AUTH_SERVICE_H_

#include <string>

#include "absl/strings/string_view.h"
#include "gallop/v1/gallop.grpc.pb.h"
#include "server/auth_authenticator.h"

namespace gallop::server {

class AuthorizingService final : public v1::Motion::Service {
 public:
  // `inner` and `authenticator` must outlive the service.
  AuthorizingService(v1::Motion::Service* inner, const Authenticator* authenticator)
      : inner_(inner), authenticator_(authenticator) {}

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
  // Authorizes `context` for `rpc`; on success runs `handler` with the caller's name set for
  // CurrentCallerName(), else logs the refusal and returns its status.
  template <typename Handler>
  grpc::Status Guard(grpc::ServerContext* context, const char* rpc, Handler handler);

  v1::Motion::Service* const inner_;
  const Authenticator* const authenticator_;
};

// The name of the caller whose rpc this thread is running inside AuthorizingService, or "-"
// outside one (no authentication configured). The sync server runs a handler on one thread
// from start to return, so a handler (its request log) may read it at any point before it
// returns; threads the handler starts see "-".
absl::string_view CurrentCallerName();

}  // namespace gallop::server

#endif  // GALLOP_SERVER_AUTH_SERVICE_H_
