// Store on PostgreSQL through libpq: the schema of PostgresSchemaMigrations() in the database a
// postgresql:// URI names, versioned in the table gallop_schema and migrated on open; the same
// statements, validation and status codes as SqliteStore (both are SqlStore).
//
// Concurrency: a fixed pool of connections, each lent to one call at a time, so reads of
// different threads run in parallel, each read of several statements in one REPEATABLE READ
// snapshot. Every write transaction first takes one advisory lock (kWriteLockKey), so writes
// are serial across threads and across every process on the database, as SQLite's one writer
// is: the duplicate check of an ingest then sees every committed ingest. The unique content
// hash still guards a writer that does not take the lock; its unique-violation returns the
// existing id. A connection the server dropped (restart) is reset when it is lent next; the
// call that met the loss fails with UNAVAILABLE.
//
// Replicas: every write NOTIFYs its change-log seq on internal::pg::kChangeChannel
// (ChangeListener in storage/pg_listener.h receives them), and a training holds a session
// advisory lock, so one replica trains at a time.
#ifndef GALLOP_STORAGE_POSTGRES_STORE_H_
#define GALLOP_STORAGE_POSTGRES_STORE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "storage/sql_store.h"

namespace gallop::storage {

namespace internal::pg {
class Connection;
}  // namespace internal::pg

// True for a database argument that names a PostgreSQL database (postgresql:// or
// postgres://); anything else is an SQLite path.
bool IsPostgresUri(absl::string_view db);

struct PostgresStoreOptions {
  // Connections in the pool, >= 1. Default 4 (the server's worker count is small).
  int connections = 4;
  // false: the pool's sessions run with synchronous_commit = off, so a commit returns before
  // the server has flushed it to its log: a server crash may lose the last commits (never
  // corrupts the database). For loading benchmark corpora. Default true.
  bool durable_commits = true;
};

class PostgresStore final : public SqlStore<internal::pg::Connection> {
 public:
  // Connects to `uri` and brings its schema up to date, in one transaction under the write
  // lock (a second process opening meanwhile waits, then sees the migrated version).
  // Errors: UNAVAILABLE when the server cannot be reached; FAILED_PRECONDITION when the
  // database does not exist, holds tables of another application, or has a schema version
  // newer than this build knows (nothing is changed); PERMISSION_DENIED; a failed migration's
  // own error (the database stays at its previous version).
  static absl::StatusOr<std::unique_ptr<PostgresStore>> Open(
      const std::string& uri, const PostgresStoreOptions& options = {});
  ~PostgresStore() override;

  // Closes every connection; always OK (committed work is on the server). Idempotent.
  absl::Status Close() override;

  // gallop_schema.version of the open database.
  int schema_version() const { return schema_version_; }

 private:
  PostgresStore() = default;
  // An idle pooled connection, waiting for one if all are lent.
  Lease Writer() override;
  Lease Reader() override { return Writer(); }
  // pg_try_advisory_lock(kTrainingLockKey) on a connection of its own, held by the returned
  // lock: closing that connection (or the death of the process) releases it.
  absl::StatusOr<std::unique_ptr<TrainingLock>> LockTrainingAcrossProcesses() override;

  std::string uri_;
  int schema_version_ = 0;
  std::vector<std::unique_ptr<internal::pg::Connection>> connections_;
  absl::Mutex pool_mu_;
  std::vector<internal::pg::Connection*> idle_ ABSL_GUARDED_BY(pool_mu_);
};

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_POSTGRES_STORE_H_
