#include "storage/open_store.h"

#include "core/status_macros.h"
#include "storage/pg_connection.h"
#include "storage/postgres_store.h"
#include "storage/sqlite_store.h"

namespace gallop::storage {

absl::StatusOr<OpenedStore> OpenStore(const std::string& db, const OpenStoreOptions& options) {
  OpenedStore opened;
  if (IsPostgresUri(db)) {
    PostgresStoreOptions postgres;
    postgres.durable_commits = options.durable_commits;
    GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<PostgresStore> store,
                            PostgresStore::Open(db, postgres));
    opened.schema_version = store->schema_version();
    opened.store = std::move(store);
    opened.backend = "PostgreSQL";
    opened.display_name = internal::pg::RedactedUri(db);
    return opened;
  }
  SqliteStoreOptions sqlite;
  sqlite.durable_commits = options.durable_commits;
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<SqliteStore> store, SqliteStore::Open(db, sqlite));
  opened.schema_version = store->schema_version();
  opened.store = std::move(store);
  opened.backend = "SQLite";
  opened.display_name = db;
  return opened;
}

}  // namespace gallop::storage
