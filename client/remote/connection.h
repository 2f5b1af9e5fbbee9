// How every remote `gallop` command reaches gallopd: the shared flags (--server, --tls, --tls-ca,
// --tls-client-cert/--tls-client-key, --token-file, --timeout), the channel built from them
// (which sends the bearer token with every call), per-call deadlines, and the translation of a
// failed call's grpc::Status into an absl::Status whose message a user can act on.
#ifndef GALLOP_CLIENT_REMOTE_CONNECTION_H_
#define GALLOP_CLIENT_REMOTE_CONNECTION_H_

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace CLI {
class App;
}  // namespace CLI
namespace grpc {
class Channel;
class ChannelArguments;
class ChannelCredentials;
class ClientContext;
class Status;
}  // namespace grpc

namespace gallop::client {

// The server address used when neither --server nor $GALLOP_SERVER gives one.
inline constexpr char kDefaultServer[] = "127.0.0.1:50051";
// The environment variable that supplies the address when --server is not given.
inline constexpr char kServerEnvVar[] = "GALLOP_SERVER";
// The environment variable that holds the bearer token when --token-file is not given.
inline constexpr char kTokenEnvVar[] = "GALLOP_TOKEN";

struct RemoteFlags {
  // host:port of gallopd as given by --server; empty means $GALLOP_SERVER, then kDefaultServer
  // (see ServerAddress()). Kept empty when not given so commands that are remote only with
  // --server (compare) can tell.
  std::string server;
  // Use TLS with the system's root certificates.
  bool tls = false;
  // PEM file of the root certificates to trust; implies TLS.
  std::string tls_ca;
  // PEM client certificate chain and its private key for mutual TLS; both or neither; imply TLS.
  std::string tls_client_cert;
  std::string tls_client_key;
  // File whose content (surrounding whitespace dropped) is the bearer token; empty means
  // $GALLOP_TOKEN, then no token.
  std::string token_file;
  // Deadline of each call, seconds; 0 means the command's own default (its Call*Deadline).
  double timeout_seconds = 0;
};

// Registers --server, --tls, --tls-ca, --tls-client-cert, --tls-client-key, --token-file and
// --timeout on `cmd`, bound to `flags` (which must outlive parsing).
void AddRemoteFlags(CLI::App* cmd, RemoteFlags& flags);

// The address to dial: flags.server, else $GALLOP_SERVER when set and not empty, else
// kDefaultServer.
std::string ServerAddress(const RemoteFlags& flags);

// The bearer token: the --token-file content, else $GALLOP_TOKEN, else "" (no token). NOT_FOUND
// when the file cannot be read; INVALID_ARGUMENT naming its source for an empty token or one
// with spaces or characters outside printable ASCII.
absl::StatusOr<std::string> BearerToken(const RemoteFlags& flags);

// Like grpc::CreateCustomChannel, and every call carries the metadata "authorization: Bearer
// <token>" unless `token` is empty. A client interceptor adds it rather than call credentials,
// which gRPC refuses on the plaintext channels gallopd serves on loopback.
std::shared_ptr<grpc::Channel> CreateChannelWithToken(
    const std::string& address, const std::shared_ptr<grpc::ChannelCredentials>& credentials,
    const grpc::ChannelArguments& arguments, const std::string& token);

// A channel to ServerAddress(flags) carrying BearerToken(flags), TLS when flags.tls,
// flags.tls_ca or a client certificate is set. Incoming messages are not size-capped (exported
// frames are as large as the server accepted them). Connection happens lazily, at the first
// call. NOT_FOUND when a --tls-* or --token-file file cannot be read; INVALID_ARGUMENT for a lone
// --tls-client-cert/--tls-client-key or a bad token.
absl::StatusOr<std::shared_ptr<grpc::Channel>> OpenChannel(const RemoteFlags& flags);

// Sets the deadline of `context` to flags.timeout_seconds from now, or `default_seconds` when
// that is 0. A default of 0 leaves the call without a deadline.
void SetDeadline(grpc::ClientContext& context, const RemoteFlags& flags, double default_seconds);

// `status` (not OK) as an absl::Status with the same code and a message that starts with
// `what` ("show 7"), gives the server's message and the code name, and says what to do for the
// codes a user can act on (server unreachable, deadline, no model yet, over a limit).
absl::Status FromGrpcStatus(const grpc::Status& status, const RemoteFlags& flags,
                            absl::string_view what);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_CONNECTION_H_
