// PostgresStore: connecting, migrating and the connection pool; the Store methods are
// SqlStore's (sql_store_impl.h) on pg::Connection.
#include "storage/postgres_store.h"

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "storage/migrations.h"
#include "storage/pg_connection.h"
#include "storage/sql_store_impl.h"

namespace gallop::storage {
namespace {

using internal::pg::Connection;

// Applies the missing steps of PostgresSchemaMigrations() under the write lock; returns the
// version the database is at.
absl::StatusOr<int> Migrate(Connection& c, const std::string& where) {
  const std::vector<Migration>& steps = PostgresSchemaMigrations();
  GALLOP_ASSIGN_OR_RETURN(auto txn, internal::pg::BeginWrite(c));
  GALLOP_ASSIGN_OR_RETURN(
      int64_t has_version_table,
      c.QueryInt64("SELECT COUNT(*) FROM information_schema.tables WHERE table_schema = "
                   "current_schema() AND table_name = 'gallop_schema'"));
  int64_t version = 0;
  if (has_version_table == 0) {
    GALLOP_ASSIGN_OR_RETURN(int64_t tables,
                            c.QueryInt64("SELECT COUNT(*) FROM information_schema.tables WHERE "
                                         "table_schema = current_schema()"));
    if (tables != 0) {
      return absl::FailedPreconditionError(absl::StrCat(
          where, " holds ", tables,
          " tables but no gallop_schema: a database of another application; refusing to "
          "modify it"));
    }
    GALLOP_RETURN_IF_ERROR(c.Exec(absl::StrCat(
        "CREATE TABLE gallop_schema (application_id BIGINT NOT NULL, version BIGINT NOT NULL); "
        "INSERT INTO gallop_schema VALUES (",
        kGallopApplicationId, ", 0)")));
  } else {
    GALLOP_ASSIGN_OR_RETURN(int64_t application_id,
                            c.QueryInt64("SELECT application_id FROM gallop_schema"));
    if (application_id != kGallopApplicationId) {
      return absl::FailedPreconditionError(
          absl::StrCat(where, " has application_id ", application_id, "; refusing to modify it"));
    }
    GALLOP_ASSIGN_OR_RETURN(version, c.QueryInt64("SELECT version FROM gallop_schema"));
  }
  GALLOP_ASSIGN_OR_RETURN(
      const int migrated,
      ApplyMigrations(c, steps, version, where, "UPDATE gallop_schema SET version = "));
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return migrated;
}

}  // namespace

bool IsPostgresUri(absl::string_view db) {
  return absl::StartsWith(db, "postgresql://") || absl::StartsWith(db, "postgres://");
}

absl::StatusOr<std::unique_ptr<PostgresStore>> PostgresStore::Open(
    const std::string& uri, const PostgresStoreOptions& options) {
  if (options.connections < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("connections ", options.connections, " is not >= 1"));
  }
  std::unique_ptr<PostgresStore> store(new PostgresStore());
  store->uri_ = uri;
  for (int i = 0; i < options.connections; ++i) {
    GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<Connection> c, Connection::Open(uri));
    if (!options.durable_commits) GALLOP_RETURN_IF_ERROR(c->Exec("SET synchronous_commit = off"));
    store->connections_.push_back(std::move(c));
  }
  const std::string where = absl::StrCat("database '", internal::pg::RedactedUri(uri), "'");
  GALLOP_ASSIGN_OR_RETURN(store->schema_version_, Migrate(*store->connections_.front(), where));
  absl::MutexLock lock(&store->pool_mu_);
  for (const auto& c : store->connections_) store->idle_.push_back(c.get());
  return store;
}

PostgresStore::~PostgresStore() { Close().IgnoreError(); }

absl::Status PostgresStore::Close() {
  {
    absl::MutexLock lock(&pool_mu_);
    idle_.clear();
  }
  connections_.clear();
  return absl::OkStatus();
}

PostgresStore::Lease PostgresStore::Writer() {
  Connection* connection = nullptr;
  {
    absl::MutexLock lock(&pool_mu_);
    pool_mu_.Await(absl::Condition(
        +[](std::vector<Connection*>* idle) { return !idle->empty(); }, &idle_));
    connection = idle_.back();
    idle_.pop_back();
  }
  connection->ResetIfBroken();
  return Lease(connection, [this, connection] {
    absl::MutexLock lock(&pool_mu_);
    idle_.push_back(connection);
  });
}

absl::StatusOr<std::unique_ptr<TrainingLock>> PostgresStore::LockTrainingAcrossProcesses() {
  class Held final : public TrainingLock {
   public:
    explicit Held(std::unique_ptr<Connection> c) : connection_(std::move(c)) {}

   private:
    std::unique_ptr<Connection> connection_;
  };
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<Connection> c, Connection::Open(uri_));
  GALLOP_ASSIGN_OR_RETURN(const int64_t locked,
                          c->QueryInt64(absl::StrCat("SELECT pg_try_advisory_lock(",
                                                     internal::pg::kTrainingLockKey, ")")));
  if (locked == 0) {
    return absl::AbortedError(
        "a training is in progress on another replica; retry when it has finished");
  }
  return std::make_unique<Held>(std::move(c));
}

// The SQL itself, shared with SqliteStore.
template class SqlStore<internal::pg::Connection>;

}  // namespace gallop::storage
