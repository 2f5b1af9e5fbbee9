#include "storage/pg_status.h"

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"

namespace gallop::storage {

absl::StatusCode PgSqlStateToStatusCode(absl::string_view s) {
  using absl::StatusCode;
  if (s.size() != 5) return StatusCode::kUnavailable;
  if (s == "00000") return StatusCode::kOk;
  if (s == "23505") return StatusCode::kAlreadyExists;
  if (s == "40001" || s == "40P01" || s == "55P03" || s == "53300" || s == "57P01" ||
      s == "57P02" || s == "57P03") {
    return StatusCode::kUnavailable;
  }
  if (s == "XX001" || s == "XX002") return StatusCode::kDataLoss;
  if (s == "53100" || s == "53200") return StatusCode::kResourceExhausted;
  if (s == "42501") return StatusCode::kPermissionDenied;
  if (s == "3D000") return StatusCode::kFailedPrecondition;
  if (s == "57014") return StatusCode::kCancelled;
  const absl::string_view sql_class = s.substr(0, 2);
  if (sql_class == "08") return StatusCode::kUnavailable;
  if (sql_class == "22" || sql_class == "23") return StatusCode::kInvalidArgument;
  if (sql_class == "54") return StatusCode::kResourceExhausted;
  if (sql_class == "28") return StatusCode::kPermissionDenied;
  return StatusCode::kInternal;
}

absl::Status PgError(absl::string_view sqlstate, absl::string_view message,
                     absl::string_view context) {
  const absl::StatusCode code = PgSqlStateToStatusCode(sqlstate);
  if (code == absl::StatusCode::kOk) return absl::OkStatus();
  message = absl::StripTrailingAsciiWhitespace(message);
  return absl::Status(code, absl::StrCat(context, ": ", message.empty() ? "no answer" : message,
                                         " (SQLSTATE ", sqlstate.empty() ? "none" : sqlstate, ")"));
}

}  // namespace gallop::storage
