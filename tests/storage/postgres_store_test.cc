// What only the PostgreSQL backend has to show on its own: opening, schema versioning and the
// refusal of foreign or newer databases, and the SQLSTATE mapping. Every Store behaviour runs on
// both backends in sqlite_store_test.cc.
#include "storage/postgres_store.h"

#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "absl/strings/str_cat.h"
#include "storage/migrations.h"
#include "storage/pg_listener.h"
#include "storage/pg_status.h"
#include "tests/postgres_server.h"
#include "tests/test_support.h"

namespace gallop::storage {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::PostgresServer;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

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
    GALLOP_REQUIRE_POSTGRES_DATABASE(uri);
    uri_ = uri;
    server_ = *PostgresServer::Shared();  // started by the line above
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
  EXPECT_THAT(store, StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("999")));
}

TEST_F(PostgresStoreTest, AMissingDatabaseIsFailedPreconditionAndNoServerIsUnavailable) {
  EXPECT_THAT(PostgresStore::Open(absl::StrCat("postgresql://gallop@127.0.0.1:", server_->port(),
                                               "/no_such_database")),
              StatusIs(absl::StatusCode::kFailedPrecondition));
  // Port 1 on loopback: nothing listens there.
  EXPECT_THAT(PostgresStore::Open("postgresql://gallop@127.0.0.1:1/gallop"),
              StatusIs(absl::StatusCode::kUnavailable));
}

TEST_F(PostgresStoreTest, TheTrainingLockExcludesEveryOtherProcessOnTheDatabase) {
  auto one = PostgresStore::Open(uri_);
  auto other = PostgresStore::Open(uri_);
  ASSERT_THAT(one, IsOk());
  ASSERT_THAT(other, IsOk());
  auto held = (*one)->TryLockTraining();
  ASSERT_THAT(held, IsOk());
  auto refused = (*other)->TryLockTraining();
  EXPECT_THAT(refused, StatusIs(absl::StatusCode::kAborted, HasSubstr("another replica")));
  held->reset();
  EXPECT_THAT((*other)->TryLockTraining(), IsOk());
}

TEST_F(PostgresStoreTest, AListenerIsNotifiedOfEachCommittedChangeOnly) {
  auto store = PostgresStore::Open(uri_);
  ASSERT_THAT(store, IsOk());
  auto listener = ChangeListener::Open(uri_);
  ASSERT_THAT(listener, IsOk());
  const int wake = eventfd(0, EFD_CLOEXEC);
  ASSERT_GE(wake, 0);
  // Nothing committed yet: the wait times out.
  EXPECT_EQ(*(*listener)->Wait(absl::Milliseconds(50), wake), 0);

  NewModel model;
  model.blob = "blob";
  ASSERT_THAT((*store)->InsertModel(model, {}, /*activate=*/false), IsOk());  // no change
  auto activated = (*store)->InsertModel(model, {}, /*activate=*/true);
  ASSERT_THAT(activated, IsOk());
  auto notified = (*listener)->Wait(absl::Seconds(30), wake);
  ASSERT_THAT(notified, IsOk());
  EXPECT_EQ(*notified, *(*store)->LatestChange());
  EXPECT_EQ(*(*listener)->Wait(absl::Milliseconds(50), wake), 0);

  // A write that fails (an unknown version) records and announces nothing.
  EXPECT_FALSE((*store)->ActivateModel(activated->version + 10).ok());
  EXPECT_EQ(*(*listener)->Wait(absl::Milliseconds(200), wake), 0);

  // The wake descriptor ends a wait at once.
  const uint64_t one = 1;
  ASSERT_EQ(write(wake, &one, sizeof one), static_cast<ssize_t>(sizeof one));
  EXPECT_EQ(*(*listener)->Wait(absl::Seconds(30), wake), 0);
  close(wake);
}

}  // namespace
}  // namespace gallop::storage
