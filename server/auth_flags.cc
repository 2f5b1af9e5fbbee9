#include "server/auth_flags.h"

#include <CLI/CLI.hpp>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "server/auth.h"

namespace gallop::server {

void AddAuthFlags(CLI::App* app, ServerOptions* o) {
  app->add_option("--token-file", o->token_file,
                  "callers' tokens, one 'SHA256HEX NAME reader|writer|admin' line each (make one "
                  "with --hash-token); re-read on SIGHUP")
      ->envname("GALLOP_TOKEN_FILE")
      ->type_name("FILE");
  app->add_option("--tls-client-ca", o->tls_client_ca,
                  "PEM roots client certificates must chain to (mutual TLS; needs --tls-cert)")
      ->envname("GALLOP_TLS_CLIENT_CA")
      ->type_name("FILE");
  app->add_option("--tls-client-role", o->tls_client_role,
                  "role of a caller known by its client certificate only (without --token-file)")
      ->envname("GALLOP_TLS_CLIENT_ROLE")
      ->capture_default_str();
  app->add_flag("--insecure", o->insecure,
                "allow a non-loopback --listen without TLS and caller credentials")
      ->envname("GALLOP_INSECURE");
  app->add_option("--hash-token", o->hash_token,
                  "print the --token-file line of caller NAME with role ROLE for the token read "
                  "from stdin, then exit (e.g. openssl rand -hex 32 > alice.token; gallopd "
                  "--hash-token alice reader < alice.token >> tokens)")
      ->expected(2)
      ->type_name("NAME ROLE");
}

absl::Status ValidateAuthFlags(const ServerOptions& o) {
  if (!o.tls_client_ca.empty() && o.tls_cert.empty()) {
    return absl::InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key");
  }
  if (absl::StatusOr<Role> role = ParseRole(o.tls_client_role); !role.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--tls-client-role ", role.status().message()));
  }
  return absl::OkStatus();
}

AuthOptions AuthOptionsFromFlags(const ServerOptions& o) {
  AuthOptions auth;
  auth.token_file = o.token_file;
  auth.client_certificates = !o.tls_client_ca.empty();
  auth.client_certificate_role = ParseRole(o.tls_client_role).value_or(Role::kReader);
  return auth;
}

absl::StatusOr<std::string> HashTokenLine(const std::vector<std::string>& name_role,
                                          absl::string_view input) {
  if (name_role.size() != 2) {
    return absl::InvalidArgumentError("--hash-token takes NAME ROLE");
  }
  absl::StatusOr<Role> role = ParseRole(name_role[1]);
  if (!role.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--hash-token ROLE ", role.status().message()));
  }
  absl::StatusOr<std::string> line =
      TokenLine(absl::StripAsciiWhitespace(input), name_role[0], *role);
  if (!line.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--hash-token: ", line.status().message(), " (the token is read from stdin)"));
  }
  return line;
}

bool AuthenticatesCallers(const ServerOptions& o) {
  return !o.token_file.empty() || !o.tls_client_ca.empty();
}

std::string DescribeAuthentication(const ServerOptions& o) {
  if (!AuthenticatesCallers(o)) {
    return "callers are not authenticated (no --token-file or --tls-client-ca)";
  }
  const bool both = !o.token_file.empty() && !o.tls_client_ca.empty();
  return absl::StrCat("callers need ", o.token_file.empty() ? "" : "a token of ", o.token_file,
                      both ? " and " : "", o.tls_client_ca.empty() ? "" : "a client certificate",
                      " (health and reflection stay open)");
}

absl::Status CheckListenExposure(const ServerOptions& o) {
  if (o.insecure || IsLoopbackListenAddress(o.listen)) return absl::OkStatus();
  const bool tls = !o.tls_cert.empty();
  const bool callers_authenticated = AuthenticatesCallers(o);
  if (tls && callers_authenticated) return absl::OkStatus();
  std::string missing;
  if (!tls) missing = "--tls-cert and --tls-key";
  if (!callers_authenticated) {
    absl::StrAppend(&missing, missing.empty() ? "" : ", and ", "--token-file or --tls-client-ca");
  }
  return absl::FailedPreconditionError(
      absl::StrCat("--listen ", o.listen,
                   " is reachable from other machines, where anyone could read, overwrite and "
                   "delete animations: add ",
                   missing,
                   ", or --insecure to accept that (e.g. in a container whose port is published "
                   "on loopback only)"));
}

absl::Status CheckMetricsExposure(const ServerOptions& o) {
  if (o.metrics_listen.empty() || o.metrics_allow_remote ||
      IsLoopbackListenAddress(o.metrics_listen)) {
    return absl::OkStatus();
  }
  return absl::FailedPreconditionError(
      absl::StrCat("--metrics-listen ", o.metrics_listen,
                   " is reachable from other machines, where anyone could read the server's "
                   "metrics over plain HTTP: add --metrics-allow-remote to accept that"));
}

}  // namespace gallop::server
