// The one place where PostgreSQL errors become absl::Status, with the codes of sqlite_status.h:
//   class 08 (connection), 57P01-57P03 (shutdown), 53300 (too many connections),
//   40001 (serialization failure), 40P01 (deadlock), 55P03 (lock not available)
//                                                    -> UNAVAILABLE (transient; retry)
//   23505 unique_violation                           -> ALREADY_EXISTS
//   other class 23 (CHECK, FOREIGN KEY, NOT NULL), class 22 (bad data) -> INVALID_ARGUMENT
//   XX001, XX002 (corrupt data or index)             -> DATA_LOSS
//   53100 disk full, 53200 out of memory, class 54   -> RESOURCE_EXHAUSTED
//   42501, class 28 (privilege, authentication)      -> PERMISSION_DENIED
//   3D000 (no such database)                         -> FAILED_PRECONDITION
//   57014 (statement cancelled)                      -> CANCELLED
//   anything else                                    -> INTERNAL (a bug in our SQL)
#ifndef GALLOP_STORAGE_PG_STATUS_H_
#define GALLOP_STORAGE_PG_STATUS_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace gallop::storage {

// Canonical code for a five-character SQLSTATE; UNAVAILABLE for an empty one (no answer from
// the server: the connection is gone).
absl::StatusCode PgSqlStateToStatusCode(absl::string_view sqlstate);

// "<context>: <message> (SQLSTATE <sqlstate>)" with PgSqlStateToStatusCode's code.
absl::Status PgError(absl::string_view sqlstate, absl::string_view message,
                     absl::string_view context);

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_PG_STATUS_H_
