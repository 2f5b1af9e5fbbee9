#include "storage/sqlite_status.h"

#include <sqlite3.h>

#include "absl/strings/str_cat.h"

namespace gallop::storage {

absl::StatusCode SqliteCodeToStatusCode(int extended_result_code) {
  switch (extended_result_code) {
    case SQLITE_CONSTRAINT_UNIQUE:
    case SQLITE_CONSTRAINT_PRIMARYKEY:
      return absl::StatusCode::kAlreadyExists;
    default:
      break;
  }
  switch (extended_result_code & 0xff) {
    case SQLITE_OK:
    case SQLITE_ROW:
    case SQLITE_DONE:
      return absl::StatusCode::kOk;
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_IOERR:
      return absl::StatusCode::kUnavailable;
    case SQLITE_CONSTRAINT:
    case SQLITE_MISMATCH:
      return absl::StatusCode::kInvalidArgument;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return absl::StatusCode::kDataLoss;
    case SQLITE_FULL:
    case SQLITE_NOMEM:
    case SQLITE_TOOBIG:
      return absl::StatusCode::kResourceExhausted;
    case SQLITE_PERM:
    case SQLITE_READONLY:
    case SQLITE_AUTH:
      return absl::StatusCode::kPermissionDenied;
    case SQLITE_CANTOPEN:
      return absl::StatusCode::kFailedPrecondition;
    case SQLITE_INTERRUPT:
      return absl::StatusCode::kCancelled;
    case SQLITE_SCHEMA:
    case SQLITE_ABORT:
      return absl::StatusCode::kAborted;
    default:
      return absl::StatusCode::kInternal;
  }
}

absl::Status SqliteError(int result_code, sqlite3* db, absl::string_view context) {
  const absl::StatusCode code = SqliteCodeToStatusCode(result_code);
  if (code == absl::StatusCode::kOk) return absl::OkStatus();
  // The connection's message is more specific ("UNIQUE constraint failed: animations.name")
  // but only describes this failure if the connection still holds the same code.
  const char* message = (db != nullptr && sqlite3_extended_errcode(db) == result_code)
                            ? sqlite3_errmsg(db)
                            : sqlite3_errstr(result_code);
  const absl::string_view generic = sqlite3_errstr(result_code);
  return absl::Status(
      code, absl::StrCat(context, ": ", message, " (sqlite code ", result_code,
                         generic == message ? "" : ", ", generic == message ? "" : generic, ")"));
}

absl::Status Annotate(const absl::Status& status, absl::string_view context) {
  if (status.ok()) return status;
  return absl::Status(status.code(), absl::StrCat(context, ": ", status.message()));
}

}  // namespace gallop::storage
