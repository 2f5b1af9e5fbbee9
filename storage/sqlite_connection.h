// Internal to storage/: RAII over one SQLite connection, its cache of prepared statements and
// its transactions. sqlite3.h stays in the .cc; callers see forward declarations only.
// Not thread-safe: a Connection and everything obtained from it belong to one thread at a time
// (SqliteStore hands connections out under its mutexes).
#ifndef GALLOP_STORAGE_SQLITE_CONNECTION_H_
#define GALLOP_STORAGE_SQLITE_CONNECTION_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

struct sqlite3;
struct sqlite3_stmt;

namespace gallop::storage::internal {

class Connection;

// A lease on a cached prepared statement. Binds are chained and their first error is reported
// by the next Step()/Run(); the destructor resets the statement and clears its bindings, so the
// cache hands it out clean next time. Column accessors are valid after Step() returned true,
// and the views they return only until the next Step() or the lease's end.
class Statement {
 public:
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&&) = delete;
  Statement(const Statement&) = delete;
  ~Statement();

  // Parameters are 1-based, as in SQLite.
  Statement& Bind(int index, int64_t value);
  Statement& Bind(int index, int value) { return Bind(index, static_cast<int64_t>(value)); }
  Statement& Bind(int index, double value);
  // Text and blobs are copied into SQLite, so temporaries are fine.
  Statement& BindText(int index, absl::string_view text);
  Statement& BindBlob(int index, absl::string_view bytes);
  // Not copied: `bytes` must stay alive and unchanged until the lease ends. For large frames.
  Statement& BindBlobNoCopy(int index, absl::string_view bytes);

  // Advances: true when a row is available, false when done.
  absl::StatusOr<bool> Step();
  // Steps once and requires completion (for INSERT/UPDATE/DELETE).
  absl::Status Run();
  // Rewinds and clears the bindings, to run the statement again within the same lease
  // (a loop of INSERTs).
  void Reset();

  int64_t ColumnInt64(int column) const;
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  absl::string_view ColumnBlob(int column) const;
  bool ColumnIsNull(int column) const;

 private:
  friend class Connection;
  Statement(sqlite3_stmt* stmt, sqlite3* db, bool* in_use);
  void RecordBind(int rc, int index);

  sqlite3_stmt* stmt_;
  sqlite3* db_;
  bool* in_use_;
  absl::Status bind_status_;
};

class Connection {
 public:
  // Opens `path` (":memory:" for a private in-memory database), creating the file when
  // `create` is set. Sets extended result codes and the busy timeout; pragmas are the
  // caller's business. FAILED_PRECONDITION when the file cannot be opened, DATA_LOSS when it
  // is not a database (detected at the first read).
  static absl::StatusOr<std::unique_ptr<Connection>> Open(const std::string& path, bool create,
                                                          int busy_timeout_ms);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one or more statements without results (DDL, pragmas).
  absl::Status Exec(absl::string_view sql);
  // Statement for `sql`, prepared on first use and cached for the connection's life. A statement
  // must not be leased twice at once (asserted): finish one lease before the next.
  absl::StatusOr<Statement> Prepare(absl::string_view sql);

  // Single-value helpers for pragmas and counts.
  absl::StatusOr<int64_t> QueryInt64(absl::string_view sql);
  absl::StatusOr<std::string> QueryText(absl::string_view sql);

  int64_t last_insert_rowid() const;
  // Rows changed by the last INSERT/UPDATE/DELETE.
  int64_t changes() const;
  sqlite3* raw() const { return db_; }

 private:
  explicit Connection(sqlite3* db) : db_(db) {}

  struct Cached {
    sqlite3_stmt* stmt = nullptr;
    // Owned here rather than in the map value so the pointer leases hold survives rehashing.
    std::unique_ptr<bool> in_use;
  };
  sqlite3* db_;
  absl::flat_hash_map<std::string, Cached> cache_;
};

// A transaction on one connection: rolled back on destruction unless Commit() succeeded.
class Transaction {
 public:
  enum class Mode {
    kRead,   // BEGIN: a consistent snapshot for several SELECTs (WAL: never blocks writers)
    kWrite,  // BEGIN IMMEDIATE: takes the write lock up front, so no deadlock upgrade later
  };
  static absl::StatusOr<Transaction> Begin(Connection& connection, Mode mode);
  Transaction(Transaction&& other) noexcept : connection_(other.connection_) {
    other.connection_ = nullptr;
  }
  Transaction& operator=(Transaction&&) = delete;
  ~Transaction();

  // All statement leases of the transaction must have ended (asserted by SQLite's own
  // bookkeeping: a pending write statement would make COMMIT fail with SQLITE_BUSY).
  absl::Status Commit();

 private:
  explicit Transaction(Connection* connection) : connection_(connection) {}
  Connection* connection_;
};

// The transactions SqlStore (sql_store.h) begins, found by argument-dependent lookup.
inline absl::StatusOr<Transaction> BeginRead(Connection& c) {
  return Transaction::Begin(c, Transaction::Mode::kRead);
}
inline absl::StatusOr<Transaction> BeginWrite(Connection& c) {
  return Transaction::Begin(c, Transaction::Mode::kWrite);
}

// What SqlStore calls once a write has recorded change `seq`: SQLite has no one to tell (its
// processes poll the change log).
inline absl::Status NotifyChange(Connection&, int64_t /*seq*/) { return absl::OkStatus(); }

}  // namespace gallop::storage::internal

#endif  // GALLOP_STORAGE_SQLITE_CONNECTION_H_
