#include "storage/sqlite_connection.h"

#include <sqlite3.h>

#include <cassert>

#include "absl/strings/str_cat.h"
#include "storage/sqlite_status.h"

namespace gallop::storage::internal {
namespace {

// Enough of the SQL to say which statement failed without flooding the message.
std::string SqlForMessage(absl::string_view sql) {
  constexpr size_t kMax = 60;
  std::string out(sql.substr(0, kMax));
  for (char& c : out) {
    if (c == '\n' || c == '\t') c = ' ';
  }
  if (sql.size() > kMax) out += "...";
  return out;
}

}  // namespace

Statement::Statement(sqlite3_stmt* stmt, sqlite3* db, bool* in_use)
    : stmt_(stmt), db_(db), in_use_(in_use) {
  assert(!*in_use_ && "statement leased twice: end the first lease before preparing again");
  *in_use_ = true;
}

Statement::Statement(Statement&& other) noexcept
    : stmt_(other.stmt_),
      db_(other.db_),
      in_use_(other.in_use_),
      bind_status_(std::move(other.bind_status_)) {
  other.stmt_ = nullptr;
}

Statement::~Statement() {
  if (stmt_ == nullptr) return;
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
  *in_use_ = false;
}

void Statement::RecordBind(int rc, int index) {
  if (rc != SQLITE_OK && bind_status_.ok()) {
    bind_status_ = SqliteError(
        rc, db_,
        absl::StrCat("bind parameter ", index, " of '", SqlForMessage(sqlite3_sql(stmt_)), "'"));
  }
}

Statement& Statement::Bind(int index, int64_t value) {
  RecordBind(sqlite3_bind_int64(stmt_, index, value), index);
  return *this;
}

Statement& Statement::Bind(int index, double value) {
  RecordBind(sqlite3_bind_double(stmt_, index, value), index);
  return *this;
}

Statement& Statement::BindText(int index, absl::string_view text) {
  RecordBind(
      sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8),
      index);
  return *this;
}

Statement& Statement::BindBlob(int index, absl::string_view bytes) {
  // A zero-length blob with a null pointer would bind NULL; "" keeps it a blob.
  RecordBind(sqlite3_bind_blob64(stmt_, index, bytes.empty() ? "" : bytes.data(), bytes.size(),
                                 SQLITE_TRANSIENT),
             index);
  return *this;
}

Statement& Statement::BindBlobNoCopy(int index, absl::string_view bytes) {
  RecordBind(sqlite3_bind_blob64(stmt_, index, bytes.empty() ? "" : bytes.data(), bytes.size(),
                                 SQLITE_STATIC),
             index);
  return *this;
}

absl::StatusOr<bool> Statement::Step() {
  if (!bind_status_.ok()) return bind_status_;
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqliteError(sqlite3_extended_errcode(db_), db_,
                     absl::StrCat("'", SqlForMessage(sqlite3_sql(stmt_)), "'"));
}

absl::Status Statement::Run() {
  absl::StatusOr<bool> row = Step();
  if (!row.ok()) return row.status();
  if (*row) {
    return absl::InternalError(absl::StrCat("'", SqlForMessage(sqlite3_sql(stmt_)),
                                            "' returned a row where none was expected"));
  }
  return absl::OkStatus();
}

void Statement::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
  bind_status_ = absl::OkStatus();
}

int64_t Statement::ColumnInt64(int column) const { return sqlite3_column_int64(stmt_, column); }

double Statement::ColumnDouble(int column) const { return sqlite3_column_double(stmt_, column); }

std::string Statement::ColumnText(int column) const {
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
  if (text == nullptr) return std::string();
  return std::string(text, static_cast<size_t>(sqlite3_column_bytes(stmt_, column)));
}

absl::string_view Statement::ColumnBlob(int column) const {
  const void* data = sqlite3_column_blob(stmt_, column);
  if (data == nullptr) return absl::string_view();
  return absl::string_view(static_cast<const char*>(data),
                           static_cast<size_t>(sqlite3_column_bytes(stmt_, column)));
}

bool Statement::ColumnIsNull(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

absl::StatusOr<std::unique_ptr<Connection>> Connection::Open(const std::string& path, bool create,
                                                             int busy_timeout_ms) {
  sqlite3* db = nullptr;
  // NOMUTEX: SQLite's own per-connection mutex is redundant, the store serialises each
  // connection. EXRESCODE: extended codes from open as well.
  int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_EXRESCODE;
  if (create) flags |= SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    absl::Status status = SqliteError(rc, db, absl::StrCat("open database '", path, "'"));
    sqlite3_close_v2(db);
    return status;
  }
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, busy_timeout_ms);
  return std::unique_ptr<Connection>(new Connection(db));
}

Connection::~Connection() {
  for (auto& [sql, cached] : cache_) {
    assert(!*cached.in_use && "connection closed while a statement lease is alive");
    sqlite3_finalize(cached.stmt);
  }
  sqlite3_close_v2(db_);
}

absl::Status Connection::Exec(absl::string_view sql) {
  const std::string text(sql);
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &error);
  sqlite3_free(error);
  if (rc != SQLITE_OK) {
    return SqliteError(sqlite3_extended_errcode(db_), db_,
                       absl::StrCat("'", SqlForMessage(sql), "'"));
  }
  return absl::OkStatus();
}

absl::StatusOr<Statement> Connection::Prepare(absl::string_view sql) {
  auto it = cache_.find(sql);
  if (it == cache_.end()) {
    sqlite3_stmt* stmt = nullptr;
    // PERSISTENT: the statement lives as long as the connection, tell the allocator so.
    const int rc = sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                                      SQLITE_PREPARE_PERSISTENT, &stmt, nullptr);
    if (rc != SQLITE_OK) {
      return SqliteError(sqlite3_extended_errcode(db_), db_,
                         absl::StrCat("prepare '", SqlForMessage(sql), "'"));
    }
    it = cache_.emplace(std::string(sql), Cached{stmt, std::make_unique<bool>(false)}).first;
  }
  return Statement(it->second.stmt, db_, it->second.in_use.get());
}

absl::StatusOr<int64_t> Connection::QueryInt64(absl::string_view sql) {
  absl::StatusOr<Statement> stmt = Prepare(sql);
  if (!stmt.ok()) return stmt.status();
  absl::StatusOr<bool> row = stmt->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::InternalError(absl::StrCat("'", SqlForMessage(sql), "' gave no row"));
  return stmt->ColumnInt64(0);
}

absl::StatusOr<std::string> Connection::QueryText(absl::string_view sql) {
  absl::StatusOr<Statement> stmt = Prepare(sql);
  if (!stmt.ok()) return stmt.status();
  absl::StatusOr<bool> row = stmt->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::InternalError(absl::StrCat("'", SqlForMessage(sql), "' gave no row"));
  return stmt->ColumnText(0);
}

int64_t Connection::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }

int64_t Connection::changes() const { return sqlite3_changes64(db_); }

absl::StatusOr<Transaction> Transaction::Begin(Connection& connection, Mode mode) {
  absl::StatusOr<Statement> begin =
      connection.Prepare(mode == Mode::kWrite ? "BEGIN IMMEDIATE" : "BEGIN");
  if (!begin.ok()) return begin.status();
  if (absl::Status s = begin->Run(); !s.ok()) return s;
  return Transaction(&connection);
}

Transaction::~Transaction() {
  if (connection_ == nullptr) return;
  // Only reached on an error path; a failed ROLLBACK leaves SQLite to roll back itself
  // (the transaction is never committed), so its status adds nothing.
  if (absl::StatusOr<Statement> rollback = connection_->Prepare("ROLLBACK"); rollback.ok()) {
    rollback->Run().IgnoreError();
  }
}

absl::Status Transaction::Commit() {
  assert(connection_ != nullptr);
  absl::StatusOr<Statement> commit = connection_->Prepare("COMMIT");
  if (!commit.ok()) return commit.status();
  absl::Status status = commit->Run();
  // After a failed COMMIT the transaction is still open; the destructor rolls it back.
  if (status.ok()) connection_ = nullptr;
  return status;
}

}  // namespace gallop::storage::internal
