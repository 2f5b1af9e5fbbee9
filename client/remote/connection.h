// How every remote `gallop` command reaches gallopd: the shared flags (--server, --tls, --tls-ca,
// --timeout), the channel built from them, per-call deadlines, and the translation of a failed
// call's grpc::Status into an absl::Status whose message a user can act on.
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
class ClientContext;
class Status;
}  // namespace grpc

namespace gallop::client {

// The server address used when neither --server nor $GALLOP_SERVER gives one.
inline constexpr char kDefaultServer[] = "127.0.0.1:50051";
// The environment variable that supplies the address when --server is not given.
inline constexpr char kServerEnvVar[] = "GALLOP_SERVER";

struct RemoteFlags {
  // host:port of gallopd as given by --server; empty means $GALLOP_SERVER, then kDefaultServer
  // (see ServerAddress()). Kept empty when not given so commands that are remote only with
  // --server (compare) can tell.
  std::string server;
  // Use TLS with the system's root certificates.
  bool tls = false;
  // PEM file of the root certificates to trust; implies TLS.
  std::string tls_ca;
  // Deadline of each call, seconds; 0 means the command's own default (its Call*Deadline).
  double timeout_seconds = 0;
};

// Registers --server, --tls, --tls-ca and --timeout on `cmd`, bound to `flags` (which must
// outlive parsing).
void AddRemoteFlags(CLI::App* cmd, RemoteFlags& flags);

// The address to dial: flags.server, else $GALLOP_SERVER when set and not empty, else
// kDefaultServer.
std::string ServerAddress(const RemoteFlags& flags);

// A channel to ServerAddress(flags), TLS when flags.tls or flags.tls_ca is set. Incoming
// messages are not size-capped (exported frames are as large as the server accepted them).
// Connection happens lazily, at the first call. NOT_FOUND when the --tls-ca file cannot be read.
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
