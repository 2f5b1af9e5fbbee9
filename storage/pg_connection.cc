#include "storage/pg_connection.h"

#include <libpq-fe.h>

#include <cstring>
#include <limits>
#include <utility>

#include "absl/base/internal/endian.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "core/status_macros.h"
#include "storage/pg_status.h"

namespace gallop::storage::internal::pg {
namespace {

// Type OIDs of the binary results read (pg_type.dat).
constexpr Oid kBool = 16, kInt8 = 20, kInt2 = 21, kInt4 = 23, kFloat4 = 700, kFloat8 = 701;

// `sql` with every ?N parameter written $N. The statements hold no string literal with '?'.
std::string ToDollarParameters(absl::string_view sql) {
  std::string out(sql);
  for (size_t i = 0; i + 1 < out.size(); ++i) {
    if (out[i] == '?' && out[i + 1] >= '0' && out[i + 1] <= '9') out[i] = '$';
  }
  return out;
}

void IgnoreNotice(void*, const char*) {}

}  // namespace

std::string RedactedUri(const std::string& uri) {
  const size_t scheme = uri.find("://");
  const size_t at = uri.find('@');
  if (scheme == std::string::npos || at == std::string::npos || at < scheme) return uri;
  const size_t colon = uri.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return uri;
  return absl::StrCat(uri.substr(0, colon + 1), "***", uri.substr(at));
}

void ResultDeleter::operator()(pg_result* result) const { PQclear(result); }

// ---- Statement -----------------------------------------------------------------------------

Statement::Param& Statement::At(int index) {
  if (index < 1) index = 1;
  if (static_cast<size_t>(index) > params_.size()) params_.resize(index);
  return params_[index - 1];
}

Statement& Statement::Bind(int index, int64_t value) {
  Param& p = At(index);
  p.owned = absl::StrCat(value);
  p.format = 0;
  return *this;
}

Statement& Statement::Bind(int index, double value) {
  Param& p = At(index);
  p.owned = absl::StrFormat("%.17g", value);
  p.format = 0;
  return *this;
}

Statement& Statement::BindText(int index, absl::string_view text) { return BindBlob(index, text); }

Statement& Statement::BindBlob(int index, absl::string_view bytes) {
  Param& p = At(index);
  p.owned = std::string(bytes);
  p.data = nullptr;
  p.format = 1;
  return *this;
}

Statement& Statement::BindBlobNoCopy(int index, absl::string_view bytes) {
  if (bytes.size() > static_cast<size_t>(std::numeric_limits<int>::max())) {
    bind_status_.Update(absl::InvalidArgumentError(
        absl::StrCat("parameter ", index, " holds ", bytes.size(), " bytes, too many")));
    return *this;
  }
  Param& p = At(index);
  p.owned.clear();
  p.data = bytes.data();
  p.length = static_cast<int>(bytes.size());
  p.format = 1;
  return *this;
}

absl::StatusOr<bool> Statement::Step() {
  if (result_ == nullptr) {
    GALLOP_RETURN_IF_ERROR(bind_status_);
    std::vector<const char*> values(params_.size());
    std::vector<int> lengths(params_.size());
    std::vector<int> formats(params_.size());
    for (size_t i = 0; i < params_.size(); ++i) {
      const Param& p = params_[i];
      values[i] = p.data != nullptr ? p.data : p.owned.c_str();
      lengths[i] = p.data != nullptr ? p.length : static_cast<int>(p.owned.size());
      formats[i] = p.format;
    }
    result_.reset(PQexecParams(connection_->conn_, sql_.c_str(), static_cast<int>(values.size()),
                               nullptr, values.data(), lengths.data(), formats.data(),
                               /*resultFormat=*/1));
    GALLOP_RETURN_IF_ERROR(connection_->Check(result_.get(), sql_));
    const char* changed = PQcmdTuples(result_.get());
    int64_t changes = 0;
    connection_->changes_ = changed != nullptr && absl::SimpleAtoi(changed, &changes) ? changes : 0;
  }
  ++row_;
  return row_ < PQntuples(result_.get());
}

absl::Status Statement::Run() { return Step().status(); }

void Statement::Reset() {
  result_.reset();
  row_ = -1;
  params_.clear();
  bind_status_ = absl::OkStatus();
}

int64_t Statement::ColumnInt64(int column) const {
  const char* v = PQgetvalue(result_.get(), row_, column);
  switch (PQftype(result_.get(), column)) {
    case kInt8:
      return static_cast<int64_t>(absl::big_endian::Load64(v));
    case kInt4:
      return static_cast<int32_t>(absl::big_endian::Load32(v));
    case kInt2:
      return static_cast<int16_t>(absl::big_endian::Load16(v));
    case kBool:
      return v[0] != 0;
    default:
      return 0;
  }
}

double Statement::ColumnDouble(int column) const {
  const char* v = PQgetvalue(result_.get(), row_, column);
  switch (PQftype(result_.get(), column)) {
    case kFloat8: {
      const uint64_t bits = absl::big_endian::Load64(v);
      double d;
      std::memcpy(&d, &bits, sizeof d);
      return d;
    }
    case kFloat4: {
      const uint32_t bits = absl::big_endian::Load32(v);
      float f;
      std::memcpy(&f, &bits, sizeof f);
      return f;
    }
    default:
      return static_cast<double>(ColumnInt64(column));
  }
}

std::string Statement::ColumnText(int column) const { return std::string(ColumnBlob(column)); }

absl::string_view Statement::ColumnBlob(int column) const {
  return absl::string_view(PQgetvalue(result_.get(), row_, column),
                           static_cast<size_t>(PQgetlength(result_.get(), row_, column)));
}

bool Statement::ColumnIsNull(int column) const {
  return PQgetisnull(result_.get(), row_, column) != 0;
}

// ---- Connection ----------------------------------------------------------------------------

absl::StatusOr<std::unique_ptr<Connection>> Connection::Open(const std::string& uri) {
  // expand_dbname: `uri` may carry every parameter; client_encoding fixes text to UTF-8.
  const char* keys[] = {"dbname", "client_encoding", "application_name", nullptr};
  const char* values[] = {uri.c_str(), "UTF8", "gallop", nullptr};
  pg_conn* conn = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (conn == nullptr) return absl::ResourceExhaustedError("out of memory for a connection");
  if (PQstatus(conn) != CONNECTION_OK) {
    const std::string message =
        absl::StrCat("cannot connect to '", RedactedUri(uri), "': ", PQerrorMessage(conn));
    PQfinish(conn);
    const absl::string_view m(message);
    if (absl::StrContains(m, "does not exist")) return absl::FailedPreconditionError(m);
    if (absl::StrContains(m, "authentication failed")) return absl::PermissionDeniedError(m);
    return absl::UnavailableError(absl::StripSuffix(m, "\n"));
  }
  PQsetNoticeProcessor(conn, &IgnoreNotice, nullptr);
  return std::unique_ptr<Connection>(new Connection(conn));
}

Connection::~Connection() { PQfinish(conn_); }

void Connection::ResetIfBroken() {
  if (PQstatus(conn_) == CONNECTION_BAD) {
    PQreset(conn_);
    if (PQstatus(conn_) == CONNECTION_OK) PQsetNoticeProcessor(conn_, &IgnoreNotice, nullptr);
  }
}

absl::Status Connection::Check(const pg_result* result, absl::string_view context) {
  const ExecStatusType status = result == nullptr ? PGRES_FATAL_ERROR : PQresultStatus(result);
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return absl::OkStatus();
  const char* sqlstate = result == nullptr ? nullptr : PQresultErrorField(result, PG_DIAG_SQLSTATE);
  const char* message = result != nullptr && *PQresultErrorMessage(result) != '\0'
                            ? PQresultErrorMessage(result)
                            : PQerrorMessage(conn_);
  // Without a SQLSTATE the server did not answer: the connection is gone.
  return PgError(sqlstate == nullptr ? "" : sqlstate, message, context);
}

absl::Status Connection::Exec(absl::string_view sql) {
  const std::string text(sql);
  Result result(PQexec(conn_, text.c_str()));
  return Check(result.get(), sql.size() > 80 ? sql.substr(0, 80) : sql);
}

absl::StatusOr<Statement> Connection::Prepare(absl::string_view sql) {
  return Statement(this, ToDollarParameters(sql));
}

absl::StatusOr<int64_t> Connection::QueryInt64(absl::string_view sql) {
  GALLOP_ASSIGN_OR_RETURN(Statement s, Prepare(sql));
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  if (!row) return absl::InternalError(absl::StrCat("no row from: ", sql));
  return s.ColumnInt64(0);
}

absl::StatusOr<std::string> Connection::QueryText(absl::string_view sql) {
  GALLOP_ASSIGN_OR_RETURN(Statement s, Prepare(sql));
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  if (!row) return absl::InternalError(absl::StrCat("no row from: ", sql));
  return s.ColumnText(0);
}

absl::Status NotifyChange(Connection& c, int64_t seq) {
  return c.Exec(absl::StrCat("SELECT pg_notify('", kChangeChannel, "', '", seq, "')"));
}

// ---- Transaction ---------------------------------------------------------------------------

absl::StatusOr<Transaction> Transaction::Begin(Connection& connection, Mode mode) {
  if (mode == Mode::kRead) {
    GALLOP_RETURN_IF_ERROR(connection.Exec("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  } else {
    GALLOP_RETURN_IF_ERROR(connection.Exec("BEGIN"));
    Transaction txn(&connection);
    GALLOP_RETURN_IF_ERROR(
        connection.Exec(absl::StrCat("SELECT pg_advisory_xact_lock(", kWriteLockKey, ")")));
    return txn;
  }
  return Transaction(&connection);
}

Transaction::~Transaction() {
  if (connection_ != nullptr) connection_->Exec("ROLLBACK").IgnoreError();
}

absl::Status Transaction::Commit() {
  Connection* c = std::exchange(connection_, nullptr);
  Result result(PQexec(c->conn_, "COMMIT"));
  GALLOP_RETURN_IF_ERROR(c->Check(result.get(), "COMMIT"));
  // COMMIT of a transaction that failed earlier rolls back and says so only here.
  if (std::strcmp(PQcmdStatus(result.get()), "ROLLBACK") == 0) {
    return absl::AbortedError("COMMIT: the transaction was rolled back");
  }
  return absl::OkStatus();
}

}  // namespace gallop::storage::internal::pg
