// Store on SQLite 3: one database file (or a private in-memory database for tests), schema
// versioned with PRAGMA user_version and migrated on open (storage/migrations.h).
//
// Durability: WAL journal with synchronous=FULL. Each commit fsyncs the WAL, so an ingest that
// returned OK survives a process crash and a power cut; NORMAL would only survive a crash of
// the process. The cost is one fsync per write transaction, small next to the analysis an
// ingest runs first.
//
// Concurrency: one writer connection behind a mutex (SQLite allows one writer at a time anyway)
// and, for file databases, a pool of reader connections: with WAL, readers see the last
// committed state and neither block nor are blocked by the writer. Multi-statement reads run in
// one read transaction, so they see a single snapshot. An in-memory database is private to its
// connection, so there all reads share the writer connection and its mutex.
// busy_timeout covers other processes on the same file (e.g. the sqlite3 shell).
#ifndef GALLOP_STORAGE_SQLITE_STORE_H_
#define GALLOP_STORAGE_SQLITE_STORE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "storage/migrations.h"
#include "storage/sql_store.h"
#include "storage/store.h"

namespace gallop::storage {

namespace internal {
class Connection;
}  // namespace internal

struct SqliteStoreOptions {
  // Reader connections of a file database, >= 0; 0 makes reads share the writer. Ignored for
  // ":memory:". Default 4 (the server's worker count is small; each connection costs its page
  // cache, about 2 MB).
  int read_connections = 4;
  // How long a statement waits for a lock held by another process before UNAVAILABLE.
  // Default 5000 ms.
  int busy_timeout_ms = 5000;
  // Upper bound of the database in pages (PRAGMA max_page_count; pages are 4096 bytes unless
  // the file says otherwise), >= 0; 0 keeps SQLite's bound (no practical limit). A write that
  // would grow the database past it fails with RESOURCE_EXHAUSTED, as on a full disk. Tests
  // use it to fill a database. Default 0.
  int64_t max_page_count = 0;
  // false: a commit returns before its write reaches the disk (PRAGMA synchronous = OFF), many
  // times faster for a bulk load of small rows. A crash of the process loses nothing, but a
  // power loss or operating-system crash may lose the last commits or corrupt the file: for
  // loading benchmark corpora, never for a server's database. Default true.
  bool durable_commits = true;
  // The schema steps; empty means SchemaMigrations(). Tests pass their own list to exercise
  // upgrades and failed upgrades.
  std::vector<Migration> migrations;
};

class SqliteStore final : public SqlStore<internal::Connection> {
 public:
  // Opens or creates the database at `path` (parent directories are created), or a fresh private
  // in-memory database for ":memory:", and brings its schema up to date. A file it creates gets
  // mode 0600 (its -wal and -shm files follow) and each folder it creates 0700, whatever the
  // umask; an existing file keeps its mode.
  // Errors: FAILED_PRECONDITION when the directory or file cannot be created or opened, when
  // the file is an SQLite database of another application, or when its schema version is newer
  // than this build knows (nothing is changed; run a newer build); DATA_LOSS when the file is
  // not a database or is corrupt; a failed migration's own error (the database stays at its
  // previous version).
  static absl::StatusOr<std::unique_ptr<SqliteStore>> Open(const std::string& path,
                                                           const SqliteStoreOptions& options = {});
  // Close()s, dropping its status.
  ~SqliteStore() override;

  // Copies the write-ahead log into the database file and empties it (wal_checkpoint(TRUNCATE)),
  // then closes every connection. OK when the checkpoint completed. Otherwise, e.g. on a full
  // disk, the connections are closed all the same and the error (the checkpoint's code, or
  // UNAVAILABLE when a reader of another connection held the log) names the database and says that
  // the WAL keeps every committed transaction, which the next Open applies: nothing is lost.
  // Idempotent (later calls return OK). No other method may be called after it.
  absl::Status Close() override;

  // PRAGMA user_version of the open database.
  int schema_version() const { return schema_version_; }

 private:
  SqliteStore() = default;

  // The writer under writer_mu_.
  Lease Writer() override;
  // An idle reader connection (waiting for one if all are busy), or the writer when there are
  // no readers.
  Lease Reader() override;

  std::string path_;
  int schema_version_ = 0;

  absl::Mutex writer_mu_;
  std::unique_ptr<internal::Connection> writer_ ABSL_GUARDED_BY(writer_mu_);

  // Owned reader connections; fixed after Open. Empty for in-memory databases.
  std::vector<std::unique_ptr<internal::Connection>> readers_;
  absl::Mutex pool_mu_;
  std::vector<internal::Connection*> idle_readers_ ABSL_GUARDED_BY(pool_mu_);
};

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_SQLITE_STORE_H_
