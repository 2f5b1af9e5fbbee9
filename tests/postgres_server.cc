#include "tests/postgres_server.h"

#include <libpq-fe.h>
#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "absl/strings/str_cat.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

std::string Quote(const std::string& s) { return absl::StrCat("'", s, "'"); }

PostgresServer* g_server = nullptr;

}  // namespace

absl::StatusOr<PostgresServer*> PostgresServer::Shared() {
  static const absl::StatusOr<PostgresServer*>* const shared = [] {
    auto server = std::unique_ptr<PostgresServer>(new PostgresServer());
    if (absl::Status started = server->Start(); !started.ok()) {
      // The directory stays, with the logs the message names.
      return new absl::StatusOr<PostgresServer*>(started);
    }
    g_server = server.release();
    std::atexit([] { g_server->Stop(); });
    return new absl::StatusOr<PostgresServer*>(g_server);
  }();
  return *shared;
}

absl::Status PostgresServer::Start() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("GALLOP_PG_BIN"); env != nullptr) candidates.push_back(env);
  for (const char* v : {"17", "16", "15"}) {
    candidates.push_back(absl::StrCat("/usr/lib/postgresql/", v, "/bin"));
  }
  for (const std::string& c : candidates) {
    if (std::filesystem::exists(c + "/initdb") && std::filesystem::exists(c + "/pg_ctl")) {
      bin_ = c;
      break;
    }
  }
  if (bin_.empty()) {
    return absl::FailedPreconditionError(
        "PostgreSQL server binaries not found (apt-get install postgresql, or set GALLOP_PG_BIN)");
  }
  char dir_template[] = "/tmp/gallop-pg-XXXXXX";
  if (mkdtemp(dir_template) == nullptr) return absl::InternalError("mkdtemp failed");
  dir_ = dir_template;
  data_dir_ = dir_ + "/data";
  if (geteuid() == 0) {
    // initdb refuses to run as root: the server runs as the unprivileged user postgres.
    const passwd* user = getpwnam("postgres");
    if (user == nullptr) {
      return absl::FailedPreconditionError("running as root and there is no user 'postgres'");
    }
    if (chown(dir_.c_str(), user->pw_uid, user->pw_gid) != 0) {
      return absl::InternalError(absl::StrCat("chown ", dir_, " failed"));
    }
    run_as_ = "runuser -u postgres -- ";
  }
  // setup.log is written by this process's shell, server.log by the server's user.
  const std::string log = dir_ + "/setup.log";
  const std::string server_log = dir_ + "/server.log";
  const std::string initdb =
      absl::StrCat(run_as_, Quote(bin_ + "/initdb"), " -D ", Quote(data_dir_),
                   " -A trust -U gallop -E UTF8 --no-sync >", Quote(log), " 2>&1");
  if (std::system(initdb.c_str()) != 0) {
    return absl::InternalError(absl::StrCat("initdb failed; see ", log));
  }
  for (int attempt = 0; attempt < 5; ++attempt) {
    port_ = FreeLoopbackPort();
    const std::string start = absl::StrCat(
        run_as_, Quote(bin_ + "/pg_ctl"), " -D ", Quote(data_dir_), " -l ", Quote(server_log),
        " -w -t 60 -o ",
        Quote(absl::StrCat("-p ", port_, " -k ", dir_,
                           " -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=200")),
        " start >>", Quote(log), " 2>&1");
    if (std::system(start.c_str()) == 0) return absl::OkStatus();
  }
  return absl::InternalError(absl::StrCat("pg_ctl start failed; see ", log, " and ", server_log));
}

void PostgresServer::Stop() {
  if (!data_dir_.empty() && port_ != 0) {
    const std::string stop = absl::StrCat(run_as_, Quote(bin_ + "/pg_ctl"), " -D ",
                                          Quote(data_dir_), " -m fast -w stop >/dev/null 2>&1");
    (void)std::system(stop.c_str());
  }
  if (!dir_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
}

absl::StatusOr<std::string> PostgresServer::CreateDatabase() {
  const std::string name = absl::StrCat("gallop_", getpid(), "_", ++databases_);
  const std::string admin = absl::StrCat("postgresql://gallop@127.0.0.1:", port_, "/postgres");
  PGconn* conn = PQconnectdb(admin.c_str());
  if (PQstatus(conn) != CONNECTION_OK) {
    const std::string message = PQerrorMessage(conn);
    PQfinish(conn);
    return absl::UnavailableError(absl::StrCat("connect to ", admin, ": ", message));
  }
  PGresult* result = PQexec(conn, absl::StrCat("CREATE DATABASE ", name).c_str());
  const bool ok = PQresultStatus(result) == PGRES_COMMAND_OK;
  const std::string message = PQerrorMessage(conn);
  PQclear(result);
  PQfinish(conn);
  if (!ok) return absl::InternalError(absl::StrCat("CREATE DATABASE ", name, ": ", message));
  return absl::StrCat("postgresql://gallop@127.0.0.1:", port_, "/", name);
}

absl::StatusOr<std::string> CreateSharedDatabase() {
  absl::StatusOr<PostgresServer*> server = PostgresServer::Shared();
  if (!server.ok()) return server.status();
  return (*server)->CreateDatabase();
}

}  // namespace gallop::testing
