// Internal to storage/: one libpq connection with the interface SqlStore (sql_store.h) runs on,
// the same as internal::Connection's (sqlite_connection.h): statements written with SQLite's
// ?N parameters (sent as $N), Step() over the rows, Column*() of the current row.
// Parameters go as text (numbers) or binary (text and blobs, so no byte is lost to quoting);
// results come back binary: integer, float8, text and bytea columns are read as such.
// libpq-fe.h stays in the .cc. Not thread-safe: a Connection belongs to one thread at a time
// (PostgresStore lends connections from its pool).
#ifndef GALLOP_STORAGE_PG_CONNECTION_H_
#define GALLOP_STORAGE_PG_CONNECTION_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

struct pg_conn;
struct pg_result;

namespace gallop::storage::internal::pg {

class Connection;

struct ResultDeleter {
  void operator()(pg_result* result) const;
};
using Result = std::unique_ptr<pg_result, ResultDeleter>;

// One statement and its result. Binds are chained and their first error is reported by the
// next Step()/Run(). The first Step() sends the statement; column accessors are valid after
// Step() returned true, and the views they return until Reset() or the statement's end.
class Statement {
 public:
  Statement(Statement&&) noexcept = default;
  Statement& operator=(Statement&&) = delete;
  Statement(const Statement&) = delete;
  ~Statement() = default;

  // Parameters are 1-based.
  Statement& Bind(int index, int64_t value);
  Statement& Bind(int index, int value) { return Bind(index, static_cast<int64_t>(value)); }
  Statement& Bind(int index, double value);
  Statement& BindText(int index, absl::string_view text);
  Statement& BindBlob(int index, absl::string_view bytes);
  // Not copied: `bytes` must stay alive and unchanged until the statement ran.
  Statement& BindBlobNoCopy(int index, absl::string_view bytes);

  // Advances: true when a row is available, false when done.
  absl::StatusOr<bool> Step();
  // Runs the statement (for INSERT/UPDATE/DELETE); rows it returns are ignored.
  absl::Status Run();
  // Forgets the result and the bindings, to run the statement again.
  void Reset();

  int64_t ColumnInt64(int column) const;
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  absl::string_view ColumnBlob(int column) const;
  bool ColumnIsNull(int column) const;

 private:
  friend class Connection;
  struct Param {
    std::string owned;
    const char* data = nullptr;
    int length = 0;
    int format = 0;  // 0 text, 1 binary
  };
  Statement(Connection* connection, std::string sql)
      : connection_(connection), sql_(std::move(sql)) {}
  Param& At(int index);

  Connection* connection_;
  std::string sql_;
  std::vector<Param> params_;
  absl::Status bind_status_;
  Result result_;
  int row_ = -1;
};

class Connection {
 public:
  // Connects to `uri` (a postgresql:// URI or key=value string). UNAVAILABLE when the server
  // cannot be reached, FAILED_PRECONDITION when the database does not exist, PERMISSION_DENIED
  // when authentication fails; the message names the URI without its password.
  static absl::StatusOr<std::unique_ptr<Connection>> Open(const std::string& uri);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one or more statements without parameters or results (DDL, BEGIN, COMMIT).
  absl::Status Exec(absl::string_view sql);
  // A statement for `sql` (SQLite parameter syntax ?N).
  absl::StatusOr<Statement> Prepare(absl::string_view sql);
  absl::StatusOr<int64_t> QueryInt64(absl::string_view sql);
  absl::StatusOr<std::string> QueryText(absl::string_view sql);
  // Rows changed by the last INSERT/UPDATE/DELETE.
  int64_t changes() const { return changes_; }
  // Reconnects when the server closed the connection (restart, network); a no-op otherwise.
  void ResetIfBroken();

 private:
  friend class Statement;
  friend class Transaction;
  explicit Connection(pg_conn* conn) : conn_(conn) {}
  // Status of `result` (null: the connection failed), with `context` in its message.
  absl::Status Check(const pg_result* result, absl::string_view context);

  pg_conn* conn_;
  int64_t changes_ = 0;
};

// A transaction on one connection: rolled back on destruction unless Commit() succeeded.
class Transaction {
 public:
  enum class Mode {
    kRead,   // REPEATABLE READ READ ONLY: one snapshot for several SELECTs
    kWrite,  // takes the store's advisory write lock: writes are serial, as in SQLite
  };
  static absl::StatusOr<Transaction> Begin(Connection& connection, Mode mode);
  Transaction(Transaction&& other) noexcept : connection_(other.connection_) {
    other.connection_ = nullptr;
  }
  Transaction& operator=(Transaction&&) = delete;
  ~Transaction();
  absl::Status Commit();

 private:
  explicit Transaction(Connection* connection) : connection_(connection) {}
  Connection* connection_;
};

// `uri` with the password of a postgresql://user:password@host URI replaced by "***", for
// messages and logs.
std::string RedactedUri(const std::string& uri);

// The key of the advisory lock every write transaction and every migration holds ("GALP").
inline constexpr int64_t kWriteLockKey = 0x47414C50;
// The key of the session advisory lock a training holds (PostgresStore::TryLockTraining):
// "GALP" in the high word, 'T' in the low.
inline constexpr int64_t kTrainingLockKey = (int64_t{0x47414C50} << 32) | 0x54;
// The channel every committed change is announced on; the payload is its seq in decimal.
inline constexpr char kChangeChannel[] = "gallop_changes";

// NOTIFY kChangeChannel with `seq`, inside the caller's write transaction: PostgreSQL delivers
// it to every listener when (and only when) the transaction commits.
absl::Status NotifyChange(Connection& c, int64_t seq);

inline absl::StatusOr<Transaction> BeginRead(Connection& c) {
  return Transaction::Begin(c, Transaction::Mode::kRead);
}
inline absl::StatusOr<Transaction> BeginWrite(Connection& c) {
  return Transaction::Begin(c, Transaction::Mode::kWrite);
}

}  // namespace gallop::storage::internal::pg

#endif  // GALLOP_STORAGE_PG_CONNECTION_H_
