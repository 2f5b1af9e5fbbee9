// The receiving end of the change notifications PostgresStore sends (NOTIFY on
// internal::pg::kChangeChannel in every write transaction): one libpq connection of its own
// that LISTENs and waits with poll() on its socket, so a follower sleeps until a change is
// committed, a timeout passes or it is woken to stop. libpq-fe.h stays in the .cc.
// Not thread-safe: one thread waits on a listener.
#ifndef GALLOP_STORAGE_PG_LISTENER_H_
#define GALLOP_STORAGE_PG_LISTENER_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

struct pg_conn;

namespace gallop::storage {

class ChangeListener {
 public:
  // Connects to `uri` and LISTENs. The errors of PostgresStore::Open's connection (UNAVAILABLE
  // when the server cannot be reached).
  static absl::StatusOr<std::unique_ptr<ChangeListener>> Open(const std::string& uri);
  ~ChangeListener();
  ChangeListener(const ChangeListener&) = delete;
  ChangeListener& operator=(const ChangeListener&) = delete;

  // Blocks until at least one notification has arrived (returns the highest seq among them,
  // > 0, all pending ones consumed), `timeout` has passed or `wake_fd` (>= 0; e.g. an eventfd)
  // is readable (returns 0 for both). UNAVAILABLE when the connection is lost: Open a new
  // listener and read the change log, since notifications sent meanwhile are gone.
  absl::StatusOr<int64_t> Wait(absl::Duration timeout, int wake_fd);

 private:
  explicit ChangeListener(pg_conn* conn) : conn_(conn) {}
  // The highest seq among the notifications libpq has already read, 0 when none.
  int64_t DrainNotifications();

  pg_conn* conn_;
};

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_PG_LISTENER_H_
