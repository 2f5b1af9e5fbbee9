// Who is calling: a call's bearer token (metadata "authorization: Bearer <token>") looked up in
// the token file, or, without a token file, the verified TLS client certificate's common name.
// The token table is replaced as a whole on Reload(), so a call sees either the old or the new
// table, never a mix.
#ifndef GALLOP_SERVER_AUTH_AUTHENTICATOR_H_
#define GALLOP_SERVER_AUTH_AUTHENTICATOR_H_

#include <grpcpp/server_context.h>

#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "server/auth.h"

namespace gallop::server {

struct AuthOptions {
  // The token file (server/auth.h); empty: callers are not asked for tokens. --token-file.
  std::string token_file;
  // The TLS layer demands and verifies client certificates (--tls-client-ca). Without a token
  // file the certificate's common name (else its subject) names the caller.
  bool client_certificates = false;
  // The role of a caller known by its certificate only; ignored with a token file (the token
  // decides). --tls-client-role, default reader.
  Role client_certificate_role = Role::kReader;
};

struct Caller {
  std::string name;
  Role role = Role::kReader;
};

class Authenticator {
 public:
  // Reads the token file when one is given; its error (NOT_FOUND, or INVALID_ARGUMENT naming
  // the line and field) otherwise.
  static absl::StatusOr<std::unique_ptr<Authenticator>> Create(const AuthOptions& options);

  // Reads the token file again and swaps the new table in. On error the old table stays and
  // the error is returned; FAILED_PRECONDITION when there is no token file. Thread-safe.
  absl::Status Reload();

  // The caller of `context`'s call. UNAUTHENTICATED when a token is required and missing,
  // malformed or unknown, or when no verified client certificate names the caller.
  // Thread-safe.
  absl::StatusOr<Caller> Authenticate(const grpc::ServerContext& context) const;

  // Authenticate(), then PERMISSION_DENIED naming the caller, its role, `rpc` and the role it
  // needs when the caller's role is below RequiredRole(rpc). Thread-safe.
  absl::StatusOr<Caller> Authorize(const grpc::ServerContext& context, absl::string_view rpc) const;

  // Entries of the current token table (0 without a token file).
  size_t num_tokens() const;

 private:
  explicit Authenticator(AuthOptions options) : options_(std::move(options)) {}
  std::shared_ptr<const std::vector<TokenEntry>> tokens() const;
  absl::StatusOr<Caller> CallerFromToken(const grpc::ServerContext& context) const;
  absl::StatusOr<Caller> CallerFromCertificate(const grpc::ServerContext& context) const;

  const AuthOptions options_;
  mutable absl::Mutex mu_;
  std::shared_ptr<const std::vector<TokenEntry>> tokens_ ABSL_GUARDED_BY(mu_);
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_AUTH_AUTHENTICATOR_H_
