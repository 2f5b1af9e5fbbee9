#include "storage/sqlite_status.h"

#include <sqlite3.h>

#include "gtest/gtest.h"
#include "tests/test_support.h"

namespace gallop::storage {
namespace {

using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

TEST(SqliteStatusTest, ResultCodesMapToCanonicalCodes) {
  struct Case {
    int rc;
    absl::StatusCode code;
  };
  const Case cases[] = {
      {SQLITE_OK, absl::StatusCode::kOk},
      {SQLITE_DONE, absl::StatusCode::kOk},
      {SQLITE_BUSY, absl::StatusCode::kUnavailable},
      {SQLITE_BUSY_SNAPSHOT, absl::StatusCode::kUnavailable},
      {SQLITE_LOCKED, absl::StatusCode::kUnavailable},
      {SQLITE_IOERR_FSYNC, absl::StatusCode::kUnavailable},
      {SQLITE_CONSTRAINT_UNIQUE, absl::StatusCode::kAlreadyExists},
      {SQLITE_CONSTRAINT_PRIMARYKEY, absl::StatusCode::kAlreadyExists},
      {SQLITE_CONSTRAINT_FOREIGNKEY, absl::StatusCode::kInvalidArgument},
      {SQLITE_CONSTRAINT_CHECK, absl::StatusCode::kInvalidArgument},
      {SQLITE_CONSTRAINT_NOTNULL, absl::StatusCode::kInvalidArgument},
      {SQLITE_CORRUPT, absl::StatusCode::kDataLoss},
      {SQLITE_CORRUPT_INDEX, absl::StatusCode::kDataLoss},
      {SQLITE_NOTADB, absl::StatusCode::kDataLoss},
      {SQLITE_FULL, absl::StatusCode::kResourceExhausted},
      {SQLITE_NOMEM, absl::StatusCode::kResourceExhausted},
      {SQLITE_TOOBIG, absl::StatusCode::kResourceExhausted},
      {SQLITE_READONLY, absl::StatusCode::kPermissionDenied},
      {SQLITE_PERM, absl::StatusCode::kPermissionDenied},
      {SQLITE_CANTOPEN, absl::StatusCode::kFailedPrecondition},
      {SQLITE_INTERRUPT, absl::StatusCode::kCancelled},
      {SQLITE_SCHEMA, absl::StatusCode::kAborted},
      {SQLITE_ERROR, absl::StatusCode::kInternal},
      {SQLITE_MISUSE, absl::StatusCode::kInternal},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(SqliteCodeToStatusCode(c.rc), c.code) << "sqlite code " << c.rc;
  }
}

TEST(SqliteStatusTest, ErrorNamesTheContextAndTheConnectionMessage) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(":memory:", &db), SQLITE_OK);
  sqlite3_extended_result_codes(db, 1);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE t (x INTEGER PRIMARY KEY)", nullptr, nullptr, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "INSERT INTO t VALUES (1)", nullptr, nullptr, nullptr), SQLITE_OK);
  const int rc = sqlite3_exec(db, "INSERT INTO t VALUES (1)", nullptr, nullptr, nullptr);
  const absl::Status status = SqliteError(sqlite3_extended_errcode(db), db, "insert into t");
  sqlite3_close(db);
  EXPECT_EQ(rc, SQLITE_CONSTRAINT_PRIMARYKEY);
  EXPECT_THAT(status, StatusIs(absl::StatusCode::kAlreadyExists,
                               HasSubstr("insert into t: UNIQUE constraint failed: t.x")));
}

}  // namespace
}  // namespace gallop::storage
