#include "server/auth_authenticator.h"

#include <grpc/grpc_security_constants.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/status_util.h"

namespace gallop::server {
namespace {

constexpr char kAuthorizationKey[] = "authorization";
constexpr absl::string_view kBearerScheme = "bearer ";

absl::Status Unauthenticated(absl::string_view why) {
  return WithReason(absl::UnauthenticatedError(
                        absl::StrCat(why, "; send the metadata 'authorization: Bearer <token>'")),
                    "INVALID_CREDENTIALS");
}

// The first value of `property` in the call's TLS auth context, or "".
std::string AuthProperty(const grpc::ServerContext& context, const char* property) {
  const std::shared_ptr<const grpc::AuthContext> auth = context.auth_context();
  if (auth == nullptr) return "";
  const std::vector<grpc::string_ref> values = auth->FindPropertyValues(property);
  if (values.empty()) return "";
  return std::string(values.front().data(), values.front().size());
}

}  // namespace

absl::StatusOr<std::unique_ptr<Authenticator>> Authenticator::Create(const AuthOptions& options) {
  std::unique_ptr<Authenticator> authenticator(new Authenticator(options));
  if (!options.token_file.empty()) {
    if (absl::Status s = authenticator->Reload(); !s.ok()) return s;
  }
  return authenticator;
}

absl::Status Authenticator::Reload() {
  if (options_.token_file.empty()) {
    return absl::FailedPreconditionError("no --token-file to reload");
  }
  absl::StatusOr<std::vector<TokenEntry>> entries = ReadTokenFile(options_.token_file);
  if (!entries.ok()) return entries.status();
  auto table = std::make_shared<const std::vector<TokenEntry>>(*std::move(entries));
  absl::MutexLock lock(&mu_);
  tokens_ = std::move(table);
  return absl::OkStatus();
}

std::shared_ptr<const std::vector<TokenEntry>> Authenticator::tokens() const {
  absl::MutexLock lock(&mu_);
  return tokens_;
}

size_t Authenticator::num_tokens() const {
  const std::shared_ptr<const std::vector<TokenEntry>> table = tokens();
  return table == nullptr ? 0 : table->size();
}

absl::StatusOr<Caller> Authenticator::CallerFromToken(const grpc::ServerContext& context) const {
  const auto& metadata = context.client_metadata();
  const auto it = metadata.find(kAuthorizationKey);
  if (it == metadata.end()) return Unauthenticated("no authorization metadata");
  const absl::string_view value(it->second.data(), it->second.size());
  // RFC 6750: the scheme name is case-insensitive.
  if (value.size() < kBearerScheme.size() ||
      !absl::EqualsIgnoreCase(value.substr(0, kBearerScheme.size()), kBearerScheme)) {
    return Unauthenticated("authorization metadata is not 'Bearer <token>'");
  }
  const absl::string_view token = absl::StripAsciiWhitespace(value.substr(kBearerScheme.size()));
  const std::shared_ptr<const std::vector<TokenEntry>> table = tokens();
  const TokenEntry* entry = table == nullptr ? nullptr : FindToken(*table, token);
  if (entry == nullptr) return Unauthenticated("unknown bearer token");
  return Caller{entry->name, entry->role};
}

absl::StatusOr<Caller> Authenticator::CallerFromCertificate(
    const grpc::ServerContext& context) const {
  // The TLS layer has verified the chain against --tls-client-ca before any call arrives; a
  // call without these properties did not come over such a connection.
  std::string name = AuthProperty(context, GRPC_X509_CN_PROPERTY_NAME);
  if (name.empty()) name = AuthProperty(context, GRPC_X509_SUBJECT_PROPERTY_NAME);
  if (name.empty()) {
    return WithReason(absl::UnauthenticatedError("no verified client certificate names the caller"),
                      "INVALID_CREDENTIALS");
  }
  return Caller{std::move(name), options_.client_certificate_role};
}

absl::StatusOr<Caller> Authenticator::Authenticate(const grpc::ServerContext& context) const {
  if (!options_.token_file.empty()) return CallerFromToken(context);
  if (options_.client_certificates) return CallerFromCertificate(context);
  return Caller{"-", Role::kAdmin};  // no authentication configured: everyone may do everything
}

absl::StatusOr<Caller> Authenticator::Authorize(const grpc::ServerContext& context,
                                                absl::string_view rpc) const {
  absl::StatusOr<Caller> caller = Authenticate(context);
  if (!caller.ok()) return caller.status();
  absl::StatusOr<Role> required = RequiredRole(rpc);
  if (!required.ok()) {
    return WithReason(absl::PermissionDeniedError(required.status().message()), "ROLE_TOO_LOW");
  }
  if (caller->role < *required) {
    return WithReasonMetadata(
        WithReason(absl::PermissionDeniedError(absl::StrCat(
                       "caller '", caller->name, "' has role ", RoleName(caller->role),
                       ", which may not call ", rpc, " (needs ", RoleName(*required), ")")),
                   "ROLE_TOO_LOW"),
        "needed_role", RoleName(*required));
  }
  return caller;
}

}  // namespace gallop::server
