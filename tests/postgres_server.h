// A real PostgreSQL server for the tests of one process: initdb in a fresh temporary directory,
// started with pg_ctl on a free loopback port (unix socket in the same directory), stopped by
// pg_ctl at exit. As root it runs as the unprivileged user `postgres` (runuser), which owns the
// directory. Binaries: $GALLOP_PG_BIN, else /usr/lib/postgresql/{17,16,15}/bin. A test's SetUp
// takes a fresh database of it with GALLOP_REQUIRE_POSTGRES_DATABASE (below).
#ifndef GALLOP_TESTS_POSTGRES_SERVER_H_
#define GALLOP_TESTS_POSTGRES_SERVER_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "tests/test_support.h"

namespace gallop::testing {

class PostgresServer {
 public:
  // The process's server, started on the first call. FAILED_PRECONDITION saying why when the
  // binaries (or, as root, the user postgres) are missing; tests GTEST_SKIP with its message.
  // INTERNAL naming the logs when the server would not start (a failure, not a skip).
  static absl::StatusOr<PostgresServer*> Shared();

  // A new empty database; its postgresql:// URI.
  absl::StatusOr<std::string> CreateDatabase();

  int port() const { return port_; }
  // The server's data directory (for tests that restart it).
  const std::string& data_dir() const { return data_dir_; }

 private:
  PostgresServer() = default;
  absl::Status Start();
  void Stop();

  std::string bin_;
  std::string dir_;
  std::string data_dir_;
  std::string run_as_;  // "runuser -u postgres --" as root, else empty
  int port_ = 0;
  int databases_ = 0;
};

// PostgresServer::Shared()->CreateDatabase(): a new empty database of the process's server, or
// the error that kept the server from starting (FAILED_PRECONDITION: nothing to run on).
absl::StatusOr<std::string> CreateSharedDatabase();

}  // namespace gallop::testing

// For a test's SetUp (or body): `var` becomes the postgresql:// URI of a new empty database of
// the process's server. The test skips, with the reason, when there is no server to start (no
// binaries, or root without a user postgres), and fails when the server or the database would
// not come up.
#define GALLOP_REQUIRE_POSTGRES_DATABASE(var)                                                     \
  const absl::StatusOr<std::string> var##_or = ::gallop::testing::CreateSharedDatabase();         \
  if (absl::IsFailedPrecondition(var##_or.status())) GTEST_SKIP() << var##_or.status().message(); \
  ASSERT_THAT(var##_or, ::gallop::testing::IsOk());                                               \
  const std::string var = *var##_or

#endif  // GALLOP_TESTS_POSTGRES_SERVER_H_
