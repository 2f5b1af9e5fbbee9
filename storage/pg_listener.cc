#include "storage/pg_listener.h"

#include <libpq-fe.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "storage/pg_connection.h"

namespace gallop::storage {
namespace {

absl::Status Lost(pg_conn* conn, absl::string_view what) {
  return absl::UnavailableError(
      absl::StrCat("change listener: ", what, ": ", conn ? PQerrorMessage(conn) : ""));
}

}  // namespace

absl::StatusOr<std::unique_ptr<ChangeListener>> ChangeListener::Open(const std::string& uri) {
  const char* keys[] = {"dbname", "client_encoding", "application_name", nullptr};
  const char* values[] = {uri.c_str(), "UTF8", "gallop-listener", nullptr};
  pg_conn* conn = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (conn == nullptr) return absl::ResourceExhaustedError("out of memory for a connection");
  std::unique_ptr<ChangeListener> listener(new ChangeListener(conn));
  if (PQstatus(conn) != CONNECTION_OK) {
    return absl::UnavailableError(absl::StrCat("change listener: cannot connect to '",
                                               internal::pg::RedactedUri(uri),
                                               "': ", PQerrorMessage(conn)));
  }
  PGresult* result = PQexec(conn, absl::StrCat("LISTEN ", internal::pg::kChangeChannel).c_str());
  const bool ok = result != nullptr && PQresultStatus(result) == PGRES_COMMAND_OK;
  PQclear(result);
  if (!ok) return Lost(conn, "LISTEN failed");
  return listener;
}

ChangeListener::~ChangeListener() { PQfinish(conn_); }

int64_t ChangeListener::DrainNotifications() {
  int64_t highest = 0;
  while (PGnotify* n = PQnotifies(conn_)) {
    int64_t seq = 0;
    // A payload that is not a seq (someone else's NOTIFY on the channel) still means "look".
    if (!absl::SimpleAtoi(n->extra, &seq) || seq < 1) seq = 1;
    highest = std::max(highest, seq);
    PQfreemem(n);
  }
  return highest;
}

absl::StatusOr<int64_t> ChangeListener::Wait(absl::Duration timeout, int wake_fd) {
  if (const int64_t seq = DrainNotifications(); seq > 0) return seq;
  const int socket = PQsocket(conn_);
  if (socket < 0) return Lost(conn_, "no socket");
  const absl::Time deadline = absl::Now() + timeout;
  while (true) {
    const int64_t left_ms = std::max<int64_t>(
        0, absl::ToInt64Milliseconds(absl::Ceil(deadline - absl::Now(), absl::Milliseconds(1))));
    pollfd fds[2] = {{socket, POLLIN, 0}, {wake_fd, POLLIN, 0}};
    const int ready = poll(fds, 2, static_cast<int>(std::min<int64_t>(left_ms, 1 << 30)));
    if (ready < 0) {
      if (errno == EINTR) continue;
      return absl::InternalError(absl::StrCat("change listener: poll: ", std::strerror(errno)));
    }
    if (fds[1].revents != 0) return 0;
    if (fds[0].revents != 0) {
      // Reads whatever arrived; fails when the server closed the connection.
      if (PQconsumeInput(conn_) == 0 || PQstatus(conn_) != CONNECTION_OK) {
        return Lost(conn_, "connection lost");
      }
      if (const int64_t seq = DrainNotifications(); seq > 0) return seq;
    }
    if (ready == 0 || absl::Now() >= deadline) return 0;
  }
}

}  // namespace gallop::storage
