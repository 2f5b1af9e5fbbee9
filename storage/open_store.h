// The database argument of gallopd (--db) and the tools: a postgresql:// (or postgres://) URI
// opens a PostgresStore, anything else an SqliteStore at that path (":memory:" included).
#ifndef GALLOP_STORAGE_OPEN_STORE_H_
#define GALLOP_STORAGE_OPEN_STORE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "storage/store.h"

namespace gallop::storage {

struct OpenedStore {
  std::unique_ptr<Store> store;
  // The schema version the database is at after the migrations on open.
  int schema_version = 0;
  // "SQLite" or "PostgreSQL".
  std::string backend;
  // `db` without a password, for logs.
  std::string display_name;
};

struct OpenStoreOptions {
  // As SqliteStoreOptions::durable_commits and PostgresStoreOptions::durable_commits: false only
  // for bulk loads of benchmark corpora. Default true.
  bool durable_commits = true;
};

// Opens (creating and migrating) the database `db` names; the errors of SqliteStore::Open or
// PostgresStore::Open.
absl::StatusOr<OpenedStore> OpenStore(const std::string& db, const OpenStoreOptions& options = {});

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_OPEN_STORE_H_
