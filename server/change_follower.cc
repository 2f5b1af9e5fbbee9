#include "server/change_follower.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "spdlog/spdlog.h"
#include "storage/pg_listener.h"

namespace gallop::server {

absl::StatusOr<std::unique_ptr<ChangeFollower>> ChangeFollower::Start(
    ModelManager* models, const ChangeFollowerOptions& options) {
  if (options.poll_interval <= absl::ZeroDuration() ||
      options.min_backoff <= absl::ZeroDuration() || options.max_backoff < options.min_backoff) {
    return absl::InvalidArgumentError(
        "change follower: poll_interval and min_backoff must be > 0 and max_backoff >= "
        "min_backoff");
  }
  const int wake_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake_fd < 0) {
    return absl::InternalError(absl::StrCat("change follower: eventfd: ", std::strerror(errno)));
  }
  std::unique_ptr<ChangeFollower> follower(new ChangeFollower(models, options, wake_fd));
  follower->thread_ = std::thread([f = follower.get()] { f->Run(); });
  return follower;
}

ChangeFollower::~ChangeFollower() {
  Stop();
  close(wake_fd_);
}

void ChangeFollower::Stop() {
  if (!stopping_.exchange(true)) {
    const uint64_t one = 1;
    // The counter only grows; a full counter (impossible here) would already wake the thread.
    [[maybe_unused]] const ssize_t written = write(wake_fd_, &one, sizeof one);
  }
  if (thread_.joinable()) thread_.join();
}

bool ChangeFollower::Sleep(absl::Duration duration) {
  pollfd fd = {wake_fd_, POLLIN, 0};
  const int ms = static_cast<int>(
      std::clamp<int64_t>(absl::ToInt64Milliseconds(duration), 0, int64_t{1} << 30));
  while (poll(&fd, 1, ms) < 0 && errno == EINTR) {
  }
  return !stopping_.load();
}

void ChangeFollower::CatchUp() {
  const absl::Status status = models_->CatchUp();
  if (!status.ok() && !catch_up_failing_) {
    spdlog::warn("replicas: catching up with the change log failed (retrying): {}",
                 status.ToString());
  } else if (status.ok() && catch_up_failing_) {
    spdlog::info("replicas: caught up with the change log again (seq {})",
                 models_->applied_change());
  }
  catch_up_failing_ = !status.ok();
}

void ChangeFollower::Run() {
  absl::Duration backoff = options_.min_backoff;
  bool reported_outage = false;
  std::unique_ptr<storage::ChangeListener> listener;
  while (!stopping_.load()) {
    if (listener == nullptr) {
      absl::StatusOr<std::unique_ptr<storage::ChangeListener>> opened =
          storage::ChangeListener::Open(options_.uri);
      if (!opened.ok()) {
        if (!reported_outage) {
          spdlog::warn("replicas: cannot listen for changes (retrying): {}",
                       opened.status().ToString());
          reported_outage = true;
        }
        if (!Sleep(backoff)) break;
        backoff = std::min(backoff * 2, options_.max_backoff);
        continue;
      }
      if (reported_outage) spdlog::info("replicas: listening for changes again");
      reported_outage = false;
      backoff = options_.min_backoff;
      listener = *std::move(opened);
      // Whatever was committed while no one listened.
      CatchUp();
      continue;
    }
    absl::StatusOr<int64_t> notified = listener->Wait(options_.poll_interval, wake_fd_);
    if (stopping_.load()) break;
    if (!notified.ok()) {
      spdlog::warn("replicas: {}; reconnecting", notified.status().ToString());
      reported_outage = true;
      listener.reset();
      continue;
    }
    // A notification, or the safety poll.
    if (*notified == 0 || *notified > models_->applied_change()) CatchUp();
  }
}

}  // namespace gallop::server
