// Keeps one replica's ModelManager current with what the other replicas on the same PostgreSQL
// database commit (docs/design.md#replicas). A thread of its own waits on a ChangeListener
// (LISTEN on the change channel) and calls ModelManager::CatchUp:
// - on each notification (a write committed somewhere; this process's own included, which
//   CatchUp recognises and skips cheaply);
// - after every (re)connection, since notifications sent while it was away are lost, and
//   CatchUp reads the change log by seq, so nothing is missed;
// - every poll_interval without a notification, as a safety net.
// The listener is reconnected with exponential backoff; Stop() wakes the thread through an
// eventfd, so it never spins and stops at once.
#ifndef GALLOP_SERVER_CHANGE_FOLLOWER_H_
#define GALLOP_SERVER_CHANGE_FOLLOWER_H_

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "server/model_manager.h"

namespace gallop::server {

struct ChangeFollowerOptions {
  // The database the store is on (a postgresql:// URI).
  std::string uri;
  // Catch up at least this often, > 0. Default 2 s.
  absl::Duration poll_interval = absl::Seconds(2);
  // Reconnection delays start at min_backoff and double up to max_backoff.
  absl::Duration min_backoff = absl::Milliseconds(100);
  absl::Duration max_backoff = absl::Seconds(5);
};

class ChangeFollower {
 public:
  // Starts following; `models` must outlive the follower. A database that cannot be reached
  // is not an error: the thread keeps retrying and catches up once it connects.
  // INVALID_ARGUMENT for durations <= 0; INTERNAL when the eventfd cannot be made.
  static absl::StatusOr<std::unique_ptr<ChangeFollower>> Start(
      ModelManager* models, const ChangeFollowerOptions& options);
  // Stop()s.
  ~ChangeFollower();
  ChangeFollower(const ChangeFollower&) = delete;
  ChangeFollower& operator=(const ChangeFollower&) = delete;

  // Wakes the thread and joins it (a CatchUp in progress finishes first). Idempotent.
  void Stop();

 private:
  ChangeFollower(ModelManager* models, const ChangeFollowerOptions& options, int wake_fd)
      : models_(models), options_(options), wake_fd_(wake_fd) {}
  void Run();
  // CatchUp, logging a failure (once until it succeeds again).
  void CatchUp();
  // Sleeps `duration` unless woken by Stop(); false when woken.
  bool Sleep(absl::Duration duration);

  ModelManager* const models_;
  const ChangeFollowerOptions options_;
  const int wake_fd_;
  std::atomic<bool> stopping_{false};
  bool catch_up_failing_ = false;
  std::thread thread_;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_CHANGE_FOLLOWER_H_
