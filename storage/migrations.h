// The SQLite schema as an ordered list of migrations. `PRAGMA user_version` records the last one
// applied; SqliteStore::Open applies the missing ones in order inside one write transaction, so
// a database is always at one listed version. Append new steps; never edit a released one.
#ifndef GALLOP_STORAGE_MIGRATIONS_H_
#define GALLOP_STORAGE_MIGRATIONS_H_

#include <cstdint>
#include <string>
#include <vector>

namespace gallop::storage {

struct Migration {
  // 1, 2, 3, ... without gaps; the user_version the database has after this step.
  int version = 0;
  std::string description;
  // One or more SQL statements, run with sqlite3_exec.
  std::string sql;
};

// `PRAGMA application_id` of every Gallop database ("GALP"), so a foreign SQLite file is refused
// rather than migrated.
inline constexpr int32_t kGallopApplicationId = 0x47414C50;

// The schema of this build, version 1 first.
const std::vector<Migration>& SchemaMigrations();

// The same steps in PostgreSQL's dialect (PostgresStore), rewritten from SchemaMigrations():
// identity columns for AUTOINCREMENT, bigint for INTEGER, double precision for REAL, bytea for
// BLOB, a cast check for json_valid. PostgreSQL keeps the version and application id in the
// table gallop_schema.
const std::vector<Migration>& PostgresSchemaMigrations();

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_MIGRATIONS_H_
