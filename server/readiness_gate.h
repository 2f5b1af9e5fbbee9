// gallop.v1.Motion while gallopd starts: the port opens at once, so health checks and load
// balancers see the server (NOT_SERVING) while it re-analyses stored animations and loads its
// model, which can take minutes on a large database. Until Open() every rpc answers UNAVAILABLE
// with the reason STARTING, naming what the server is doing; from Open() on every call goes,
// untouched, to the service given.
#ifndef GALLOP_SERVER_READINESS_GATE_H_
#define GALLOP_SERVER_READINESS_GATE_H_

#include <atomic>
#include <string>

#include "absl/synchronization/mutex.h"
#include "server/motion_decorator.h"

namespace gallop::server {

class ReadinessGate final : public MotionDecorator {
 public:
  ReadinessGate() = default;

  // What the server is doing, quoted in the refusals until Open(); e.g. "re-analysing stored
  // animations (120 of 5000)". Thread-safe.
  void SetStage(std::string stage);
  // From now on every call goes to `inner`, which must outlive the gate's server.
  void Open(v1::Motion::Service* inner);

 protected:
  // UNAVAILABLE (reason STARTING) before Open(), else `call` on the inner service.
  grpc::Status Around(grpc::ServerContext* context, const char* rpc, Call call) override;

 private:
  std::atomic<v1::Motion::Service*> inner_{nullptr};
  mutable absl::Mutex mutex_;
  std::string stage_ ABSL_GUARDED_BY(mutex_) = "starting";
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_READINESS_GATE_H_
