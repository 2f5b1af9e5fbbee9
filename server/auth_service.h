// gallop.v1.Motion behind authentication: every rpc first asks the Authenticator who calls and
// whether that caller's role allows the rpc, and only then hands the call, untouched, to the
// wrapped service. A refused call never reaches the wrapped handler, so nothing of its stream
// is read.
//
// A decorating service rather than a grpc::AuthMetadataProcessor (which plaintext servers do
// not run) or a server interceptor (which cannot end a call before its handler runs).
#ifndef GALLOP_SERVER_AUTH_SERVICE_H_
#define GALLOP_SERVER_AUTH_SERVICE_H_

#include <string>

#include "absl/strings/string_view.h"
#include "server/auth_authenticator.h"
#include "server/motion_decorator.h"

namespace gallop::server {

class AuthorizingService final : public MotionDecorator {
 public:
  // `inner` and `authenticator` must outlive the service.
  AuthorizingService(v1::Motion::Service* inner, const Authenticator* authenticator)
      : inner_(inner), authenticator_(authenticator) {}

 protected:
  // Authorizes `context` for `rpc`; on success runs `call` on the inner service with the
  // caller's name set for CurrentCallerName(), else logs the refusal and returns its status.
  grpc::Status Around(grpc::ServerContext* context, const char* rpc, Call call) override;

 private:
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
