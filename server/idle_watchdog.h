// Ends uploads whose client stops sending: a synchronous gRPC handler blocked in Read() waits
// for the next message for as long as the connection lives, so a client that opens an upload
// and goes quiet would hold a thread and its buffered frames forever. Each upload registers a
// Watch and touches it on every message; a watch idle for longer than the timeout has its
// cancel action run (the service's: ServerContext::TryCancel), once. One thread for all watches.
#ifndef GALLOP_SERVER_IDLE_WATCHDOG_H_
#define GALLOP_SERVER_IDLE_WATCHDOG_H_

#include <atomic>
#include <functional>
#include <memory>
#include <set>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace gallop::server {

class IdleWatchdog {
 public:
  // `timeout` > 0; an idle watch is noticed within timeout + a quarter of it (at most 1 s more).
  explicit IdleWatchdog(absl::Duration timeout);
  // Stops and joins the thread; every Watch must be gone by then.
  ~IdleWatchdog();
  IdleWatchdog(const IdleWatchdog&) = delete;
  IdleWatchdog& operator=(const IdleWatchdog&) = delete;

  // One upload's registration, from Watch() until destroyed.
  class Watch {
   public:
    ~Watch();
    Watch(const Watch&) = delete;
    Watch& operator=(const Watch&) = delete;
    // The client sent something: the idle time starts again.
    void Touch();
    // Whether the cancel action ran because the watch was idle too long.
    bool timed_out() const { return timed_out_.load(); }

   private:
    friend class IdleWatchdog;
    Watch(IdleWatchdog* dog, std::function<void()> cancel);
    IdleWatchdog* const dog_;
    const std::function<void()> cancel_;
    std::atomic<int64_t> last_active_ns_;
    std::atomic<bool> timed_out_{false};
  };

  // Registers an upload; `cancel` runs on the watchdog's thread, at most once, while the watch
  // exists.
  std::unique_ptr<Watch> Start(std::function<void()> cancel);

  absl::Duration timeout() const { return timeout_; }

 private:
  void Loop();

  const absl::Duration timeout_;
  absl::Mutex mu_;
  std::set<Watch*> watches_ ABSL_GUARDED_BY(mu_);
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  std::unique_ptr<std::thread> thread_;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_IDLE_WATCHDOG_H_
