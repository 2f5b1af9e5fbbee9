// What only the PostgreSQL backend has to show on its own: opening, schema versioning and the
// refusal of foreign or newer databases, and the SQLSTATE mapping. Every Store behaviour runs on
// both backends in sqlite_store_test.cc.
#include "storage/postgres_store.h"

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include "absl/strings/str_cat.h"
#include "storage/migrations.h"
#include "storage/pg_status.h"
#include "tests/postgres_server.h"
#include "tests/test_support.h"

namespace gallop::storage {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::PostgresServer;
using ::gallop::testing::StatusIs;

TEST(PgStatusTest, SqlStatesMapToTheCodesOfTheSqliteBackend) {
  EXPECT_EQ(PgSqlStateToStatusCode("23505"), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(PgSqlStateToStatusCode("23503"), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PgSqlStateToStatusCode("23514"), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PgSqlStateToStatusCode("40001"), absl::StatusCode::kUnavailable);
  EXPECT_EQ(PgSqlStateToStatusCode("40P01"), absl::StatusCode::kUnavailable);
  EXPECT_EQ(PgSqlStateToStatusCode("08006"), absl::StatusCode::kUnavailable);
  EXPECT_EQ(PgSqlStateToStatusCode(""), absl::StatusCode::kUnavailable);
  EXPECT_EQ(PgSqlStateToStatusCode("53100"), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(PgSqlStateToStatusCode("XX001"), absl::StatusCode::kDataLoss);
  EXPECT_EQ(PgSqlStateToStatusCode("42501"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(PgSqlStateToStatusCode("57014"), absl::StatusCode::kCancelled);
  EXPECT_EQ(PgSqlStateToStatusCode("42P01"), absl::StatusCode::kInternal);
}

TEST(PgStatusTest, UriArgumentsChooseTheBackend) {
  EXPECT_TRUE(IsPostgresUri("postgresql://gallop@127.0.0.1:5432/gallop"));
  EXPECT_TRUE(IsPostgresUri("postgres://gallop@localhost/gallop"));
  EXPECT_FALSE(IsPostgresUri("var/gallop.db"));
  EXPECT_FALSE(IsPostgresUri(":memory:"));
}

class PostgresStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<PostgresServer*> server = PostgresServer::Shared();
    if (absl::IsFailedPrecondition(server.status())) GTEST_SKIP() << server.status().message();
    ASSERT_THAT(server, IsOk());
    server_ = *server;
    absl::StatusOr<std::string> uri = server_->CreateDatabase();
    ASSERT_THAT(uri, IsOk());
    uri_ = *uri;
  }

  // Runs `sql` on the test's database outside any store.
  void Exec(const std::string& sql) {
    PGconn* conn = PQconnectdb(uri_.c_str());
    ASSERT_EQ(PQstatus(conn), CONNECTION_OK) << PQerrorMessage(conn);
    PGresult* result = PQexec(conn, sql.c_str());
    EXPECT_EQ(PQresultStatus(result), PGRES_COMMAND_OK) << PQerrorMessage(conn);
    PQclear(result);
    PQfinish(conn);
  }

  PostgresServer* server_ = nullptr;
  std::string uri_;
};

TEST_F(PostgresStoreTest, ANewDatabaseIsMigratedToTheLatestVersionAndReopensUnchanged) {
  {
    auto store = PostgresStore::Open(uri_);
    ASSERT_THAT(store, IsOk());
    EXPECT_EQ((*store)->schema_version(), PostgresSchemaMigrations().back().version);
    EXPECT_THAT((*store)->Close(), IsOk());
  }
  auto again = PostgresStore::Open(uri_);
  ASSERT_THAT(again, IsOk());
  EXPECT_EQ((*again)->schema_version(), SchemaMigrations().back().version);
  EXPECT_EQ(*(*again)->CountAnimations(), 0);
}

TEST_F(PostgresStoreTest, ADatabaseOfAnotherApplicationIsRefusedUntouched) {
  Exec("CREATE TABLE invoices (id BIGINT PRIMARY KEY)");
  auto store = PostgresStore::Open(uri_);
  EXPECT_THAT(store, StatusIs(absl::StatusCode::kFailedPrecondition));
  // Succeeds only if the refused Open created no table of its own.
  Exec("CREATE TABLE gallop_schema (x INTEGER)");
}

TEST_F(PostgresStoreTest, ANewerSchemaVersionIsRefused) {
  { ASSERT_THAT(PostgresStore::Open(uri_), IsOk()); }
  Exec("UPDATE gallop_schema SET version = 999");
  auto store = PostgresStore::Open(uri_);
  EXPECT_THAT(store, StatusIs(absl::StatusCode::kFailedPrecondition));
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("999"), absl::string_view::npos) << store.status();
}

TEST_F(PostgresStoreTest, AMissingDatabaseIsFailedPreconditionAndNoServerIsUnavailable) {
  EXPECT_THAT(PostgresStore::Open(absl::StrCat("postgresql://gallop@127.0.0.1:", server_->port(),
                                               "/no_such_database")),
              StatusIs(absl::StatusCode::kFailedPrecondition));
  // Port 1 on loopback: nothing listens there.
  EXPECT_THAT(PostgresStore::Open("postgresql://gallop@127.0.0.1:1/gallop"),
              StatusIs(absl::StatusCode::kUnavailable));
}

}  // namespace
}  // namespace gallop::storage
