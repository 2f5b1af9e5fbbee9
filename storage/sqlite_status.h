// The one place where SQLite result codes become absl::Status. Codes follow STYLE.md:
//   SQLITE_BUSY, SQLITE_LOCKED, SQLITE_IOERR*       -> UNAVAILABLE (transient; retry)
//   SQLITE_CONSTRAINT_UNIQUE / _PRIMARYKEY           -> ALREADY_EXISTS
//   other SQLITE_CONSTRAINT_* (CHECK, FOREIGN KEY,
//     NOT NULL, ...)                                 -> INVALID_ARGUMENT
//   SQLITE_CORRUPT*, SQLITE_NOTADB                   -> DATA_LOSS
//   SQLITE_FULL, SQLITE_NOMEM, SQLITE_TOOBIG         -> RESOURCE_EXHAUSTED
//   SQLITE_IOERR* with errno ENOSPC, EFBIG, EDQUOT   -> RESOURCE_EXHAUSTED (SqliteError only)
//   SQLITE_PERM, SQLITE_READONLY*, SQLITE_AUTH       -> PERMISSION_DENIED
//   SQLITE_CANTOPEN*                                 -> FAILED_PRECONDITION (fix the path)
//   SQLITE_INTERRUPT                                 -> CANCELLED
//   SQLITE_SCHEMA, SQLITE_ABORT                      -> ABORTED (retry the transaction)
//   anything else (SQLITE_ERROR, MISUSE, RANGE, ...) -> INTERNAL (a bug in our SQL)
// A schema newer than this build is reported by the store itself as FAILED_PRECONDITION.
#ifndef GALLOP_STORAGE_SQLITE_STATUS_H_
#define GALLOP_STORAGE_SQLITE_STATUS_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

struct sqlite3;

namespace gallop::storage {

// Canonical code for an (extended) SQLite result code; OK for SQLITE_OK, SQLITE_ROW, SQLITE_DONE.
absl::StatusCode SqliteCodeToStatusCode(int extended_result_code);

// Status for a failed SQLite call: "<context>: <message> (<code name>)". `db` may be null; when
// given, its error message is used if it belongs to this result code. A full volume or file
// size limit (SQLITE_FULL, or an I/O error with errno ENOSPC, EFBIG or EDQUOT from `db`) gives
// RESOURCE_EXHAUSTED "<context>: database or disk is full: free space on the volume holding
// '<database file>' ...".
absl::Status SqliteError(int result_code, sqlite3* db, absl::string_view context);

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_SQLITE_STATUS_H_
