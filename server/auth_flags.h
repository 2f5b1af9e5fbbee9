// gallopd's authentication flags (the auth block of ServerOptions): their registration, their
// validation, and the secure-by-default rule for what --listen may expose.
#ifndef GALLOP_SERVER_AUTH_FLAGS_H_
#define GALLOP_SERVER_AUTH_FLAGS_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/auth_authenticator.h"
#include "server/server_options.h"

namespace CLI {
class App;
}  // namespace CLI

namespace gallop::server {

// Registers --token-file, --tls-client-ca, --tls-client-role, --insecure and --hash-token on
// `app`, writing into `*options` (which must outlive the parse).
void AddAuthFlags(CLI::App* app, ServerOptions* options);

// INVALID_ARGUMENT naming the flag: --tls-client-ca without --tls-cert/--tls-key, or a
// --tls-client-role that is not reader, writer or admin.
absl::Status ValidateAuthFlags(const ServerOptions& options);

// The Authenticator's options from validated flags.
AuthOptions AuthOptionsFromFlags(const ServerOptions& options);

// The --hash-token output for `name_role` (NAME ROLE) and the token in `input` (stdin; leading
// and trailing whitespace is dropped): "HASH NAME ROLE". INVALID_ARGUMENT naming the field.
absl::StatusOr<std::string> HashTokenLine(const std::vector<std::string>& name_role,
                                          absl::string_view input);

// True when calls need credentials: --token-file or --tls-client-ca is given.
bool AuthenticatesCallers(const ServerOptions& options);

// One line for the start-up log: what callers must present ("callers need a token of FILE and
// a client certificate (health and reflection stay open)"), or that they are not authenticated.
std::string DescribeAuthentication(const ServerOptions& options);

// FAILED_PRECONDITION saying which flags to add when --listen is reachable from other machines
// (not loopback, server/auth.h IsLoopbackListenAddress) and calls would arrive in plaintext or
// unauthenticated: such a listener needs --tls-cert/--tls-key and --token-file or
// --tls-client-ca, or --insecure.
absl::Status CheckListenExposure(const ServerOptions& options);

// FAILED_PRECONDITION when --metrics-listen is reachable from other machines (not loopback, as
// for --listen) without --metrics-allow-remote: the endpoint is plain HTTP that anyone who
// reaches it can read, whatever protects --listen. OK when there is no --metrics-listen.
absl::Status CheckMetricsExposure(const ServerOptions& options);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_AUTH_FLAGS_H_
