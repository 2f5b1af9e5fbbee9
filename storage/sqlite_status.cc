#include "storage/sqlite_status.h"

#include <sqlite3.h>

#include <cerrno>
#include <string>
#include <system_error>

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

namespace {

bool IsOutOfSpaceErrno(int error) { return error == ENOSPC || error == EFBIG || error == EDQUOT; }

// The errno of `db`'s failed write when it says the volume or the process's file size limit
// (RLIMIT_FSIZE, EFBIG once SIGXFSZ is ignored) left no room; else 0. sqlite3_system_errno is
// often cleared by the rollback that follows a failed commit, so the last errno of the database
// file and of its log (which SQLite keeps per file) are asked as well.
int OutOfSpaceErrno(sqlite3* db) {
  if (db == nullptr) return 0;
  if (const int error = sqlite3_system_errno(db); IsOutOfSpaceErrno(error)) return error;
  int error = 0;
  if (sqlite3_file_control(db, "main", SQLITE_FCNTL_LAST_ERRNO, &error) == SQLITE_OK &&
      IsOutOfSpaceErrno(error)) {
    return error;
  }
  sqlite3_file* log = nullptr;
  if (sqlite3_file_control(db, "main", SQLITE_FCNTL_JOURNAL_POINTER, &log) == SQLITE_OK &&
      log != nullptr && log->pMethods != nullptr &&
      log->pMethods->xFileControl(log, SQLITE_FCNTL_LAST_ERRNO, &error) == SQLITE_OK &&
      IsOutOfSpaceErrno(error)) {
    return error;
  }
  return 0;
}

// RESOURCE_EXHAUSTED saying what to free, not which request to shrink: no upload limit
// (--max-*) caused it, and a smaller upload would fail the same way.
absl::Status OutOfSpaceError(int result_code, sqlite3* db, int system_errno,
                             absl::string_view context) {
  const char* file = db != nullptr ? sqlite3_db_filename(db, "main") : nullptr;
  const std::string where = file != nullptr && *file != '\0'
                                ? absl::StrCat("the volume holding '", file, "'")
                                : std::string("the database's volume");
  const std::string reason =
      system_errno == 0
          ? std::string()
          : absl::StrCat(", errno ", system_errno, ": ",
                         std::error_code(system_errno, std::generic_category()).message());
  return absl::ResourceExhaustedError(
      absl::StrCat(context, ": database or disk is full: free space on ", where,
                   system_errno == EFBIG ? " or raise the file size limit (ulimit -f)" : "",
                   " (sqlite code ", result_code, reason, ")"));
}

}  // namespace

absl::Status SqliteError(int result_code, sqlite3* db, absl::string_view context) {
  const absl::StatusCode code = SqliteCodeToStatusCode(result_code);
  if (code == absl::StatusCode::kOk) return absl::OkStatus();
  // SQLITE_FULL, or an I/O error caused by the lack of space.
  if ((result_code & 0xff) == SQLITE_FULL) return OutOfSpaceError(result_code, db, 0, context);
  if ((result_code & 0xff) == SQLITE_IOERR) {
    if (const int error = OutOfSpaceErrno(db); error != 0) {
      return OutOfSpaceError(result_code, db, error, context);
    }
  }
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

}  // namespace gallop::storage
