// SqliteStore: opening, configuring, migrating and closing SQLite databases; the Store methods
// are SqlStore's (sql_store_impl.h), run on the connections lent by Writer() and Reader().
#include "storage/sqlite_store.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "storage/database_file.h"
#include "storage/sql_store_impl.h"
#include "storage/sqlite_connection.h"
#include "storage/sqlite_status.h"

namespace gallop::storage {
namespace {

using internal::Connection;
using internal::Statement;
using internal::Transaction;

// Copies the whole WAL into the database file and truncates it. UNAVAILABLE when a reader of
// another process kept it from completing within the busy timeout.
absl::Status CheckpointLog(Connection& c) {
  GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare("PRAGMA wal_checkpoint(TRUNCATE)"));
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  if (row && s.ColumnInt64(0) != 0) {
    return absl::UnavailableError("a reader of another connection kept it from completing");
  }
  return absl::OkStatus();
}

// ---- open and migrate ----------------------------------------------------------------------

absl::Status ConfigureConnection(Connection& c, bool in_memory, bool writer,
                                 const SqliteStoreOptions& options) {
  if (!in_memory && writer) {
    // Persistent in the file: set once by the writer, readers open in WAL mode afterwards.
    GALLOP_ASSIGN_OR_RETURN(std::string mode, c.QueryText("PRAGMA journal_mode = WAL"));
    if (mode != "wal") {
      return absl::FailedPreconditionError(
          absl::StrCat("cannot use a write-ahead log (journal mode is '", mode, "')"));
    }
  }
  GALLOP_RETURN_IF_ERROR(c.Exec(options.durable_commits
                                    ? "PRAGMA foreign_keys = ON; PRAGMA synchronous = FULL;"
                                    : "PRAGMA foreign_keys = ON; PRAGMA synchronous = OFF;"));
  GALLOP_ASSIGN_OR_RETURN(int64_t foreign_keys, c.QueryInt64("PRAGMA foreign_keys"));
  if (foreign_keys != 1) {
    return absl::FailedPreconditionError("this SQLite build does not enforce foreign keys");
  }
  // Readers can never write by mistake; a write there fails instead of taking the lock.
  if (!writer) GALLOP_RETURN_IF_ERROR(c.Exec("PRAGMA query_only = ON"));
  if (options.max_page_count > 0) {
    GALLOP_RETURN_IF_ERROR(
        c.QueryInt64(absl::StrCat("PRAGMA max_page_count = ", options.max_page_count)).status());
  }
  return absl::OkStatus();
}

absl::StatusOr<int> Migrate(Connection& c, const std::vector<Migration>& steps,
                            const std::string& path) {
  // One write transaction around the check and every step: a second process opening the same
  // file waits on the lock and then sees the migrated version.
  GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
  GALLOP_ASSIGN_OR_RETURN(int64_t version, c.QueryInt64("PRAGMA user_version"));
  GALLOP_ASSIGN_OR_RETURN(int64_t application_id, c.QueryInt64("PRAGMA application_id"));
  GALLOP_ASSIGN_OR_RETURN(int64_t tables,
                          c.QueryInt64("SELECT COUNT(*) FROM sqlite_schema WHERE type = 'table'"));
  const bool ours = application_id == kGallopApplicationId;
  if (!ours && (version != 0 || tables != 0)) {
    return absl::FailedPreconditionError(
        absl::StrCat("'", path, "' is an SQLite database of another application (application_id ",
                     application_id, ", user_version ", version, "); refusing to modify it"));
  }
  GALLOP_ASSIGN_OR_RETURN(const int migrated,
                          ApplyMigrations(c, steps, version, absl::StrCat("database '", path, "'"),
                                          "PRAGMA user_version = "));
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return migrated;
}

}  // namespace

// ---- SqliteStore ---------------------------------------------------------------------------

SqliteStore::Lease SqliteStore::Writer() ABSL_NO_THREAD_SAFETY_ANALYSIS {
  writer_mu_.Lock();
  return Lease(writer_.get(), [this]() ABSL_NO_THREAD_SAFETY_ANALYSIS { writer_mu_.Unlock(); });
}

SqliteStore::Lease SqliteStore::Reader() {
  if (readers_.empty()) return Writer();
  Connection* connection = nullptr;
  {
    absl::MutexLock lock(&pool_mu_);
    pool_mu_.Await(absl::Condition(
        +[](std::vector<Connection*>* idle) { return !idle->empty(); }, &idle_readers_));
    connection = idle_readers_.back();
    idle_readers_.pop_back();
  }
  return Lease(connection, [this, connection] {
    absl::MutexLock lock(&pool_mu_);
    idle_readers_.push_back(connection);
  });
}

absl::StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Open(const std::string& path,
                                                               const SqliteStoreOptions& options) {
  if (path.empty()) return Invalid("database path is empty");
  if (options.read_connections < 0 || options.busy_timeout_ms < 0 || options.max_page_count < 0) {
    return Invalid("read_connections, busy_timeout_ms and max_page_count must be >= 0");
  }
  const bool in_memory = path == ":memory:";
  if (!in_memory) GALLOP_RETURN_IF_ERROR(internal::CreatePrivateDatabaseFile(path));

  std::unique_ptr<SqliteStore> store(new SqliteStore());
  store->path_ = path;
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<Connection> writer,
                          Connection::Open(path, /*create=*/true, options.busy_timeout_ms));
  const std::string where = absl::StrCat("database '", path, "'");
  GALLOP_RETURN_IF_ERROR(
      Annotate(ConfigureConnection(*writer, in_memory, /*writer=*/true, options), where));
  GALLOP_ASSIGN_OR_RETURN(
      store->schema_version_,
      Migrate(*writer, options.migrations.empty() ? SchemaMigrations() : options.migrations, path));
  if (!in_memory) {
    for (int i = 0; i < options.read_connections; ++i) {
      GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<Connection> reader,
                              Connection::Open(path, /*create=*/false, options.busy_timeout_ms));
      GALLOP_RETURN_IF_ERROR(
          Annotate(ConfigureConnection(*reader, in_memory, /*writer=*/false, options), where));
      store->readers_.push_back(std::move(reader));
    }
  }
  {
    absl::MutexLock lock(&store->writer_mu_);
    store->writer_ = std::move(writer);
  }
  absl::MutexLock lock(&store->pool_mu_);
  for (const auto& reader : store->readers_) store->idle_readers_.push_back(reader.get());
  return store;
}

SqliteStore::~SqliteStore() { Close().IgnoreError(); }

absl::Status SqliteStore::Close() {
  // Readers first: then no connection of this process holds the log while it is checkpointed.
  {
    absl::MutexLock lock(&pool_mu_);
    idle_readers_.clear();
  }
  readers_.clear();
  absl::MutexLock lock(&writer_mu_);
  if (writer_ == nullptr) return absl::OkStatus();
  const absl::Status checkpoint = path_ == ":memory:" ? absl::OkStatus() : CheckpointLog(*writer_);
  writer_.reset();
  if (checkpoint.ok()) return checkpoint;
  return absl::Status(
      checkpoint.code(),
      absl::StrCat("database '", path_, "': the checkpoint at close failed (", checkpoint.message(),
                   "); the write-ahead log '", path_,
                   "-wal' keeps every committed transaction and the next open applies it"));
}

// The SQL itself, shared with the other backends.
template class SqlStore<internal::Connection>;

}  // namespace gallop::storage
