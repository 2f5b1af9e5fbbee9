#include "server/idle_watchdog.h"

#include <algorithm>
#include <thread>

#include "absl/time/clock.h"

namespace gallop::server {
namespace {

int64_t NowNs() { return absl::GetCurrentTimeNanos(); }

}  // namespace

IdleWatchdog::Watch::Watch(IdleWatchdog* dog, std::function<void()> cancel)
    : dog_(dog), cancel_(std::move(cancel)), last_active_ns_(NowNs()) {}

IdleWatchdog::Watch::~Watch() {
  absl::MutexLock lock(&dog_->mu_);
  dog_->watches_.erase(this);
}

void IdleWatchdog::Watch::Touch() { last_active_ns_.store(NowNs()); }

IdleWatchdog::IdleWatchdog(absl::Duration timeout)
    : timeout_(timeout), thread_(std::make_unique<std::thread>([this] { Loop(); })) {}

IdleWatchdog::~IdleWatchdog() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  thread_->join();
}

std::unique_ptr<IdleWatchdog::Watch> IdleWatchdog::Start(std::function<void()> cancel) {
  std::unique_ptr<Watch> watch(new Watch(this, std::move(cancel)));
  absl::MutexLock lock(&mu_);
  watches_.insert(watch.get());
  return watch;
}

void IdleWatchdog::Loop() {
  const absl::Duration period = std::min(timeout_ / 4, absl::Seconds(1));
  const int64_t timeout_ns = absl::ToInt64Nanoseconds(timeout_);
  absl::MutexLock lock(&mu_);
  while (!stop_) {
    mu_.AwaitWithTimeout(absl::Condition(&stop_), period);
    if (stop_) break;
    const int64_t now = NowNs();
    // Under mu_, so no watch is destroyed while its cancel action runs.
    for (Watch* watch : watches_) {
      if (watch->timed_out_.load() || now - watch->last_active_ns_.load() <= timeout_ns) continue;
      watch->timed_out_.store(true);
      watch->cancel_();
    }
  }
}

}  // namespace gallop::server
