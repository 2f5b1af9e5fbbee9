// gallopd's configuration: command-line flags, each with an environment variable
// (GALLOP_<FLAG>, e.g. GALLOP_LISTEN, GALLOP_DB) that supplies the value when the flag is not
// given. Parsed with CLI11 in main; validated here.
#ifndef GALLOP_SERVER_SERVER_OPTIONS_H_
#define GALLOP_SERVER_SERVER_OPTIONS_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/method.h"
#include "server/ingest_stream.h"

namespace CLI {
class App;
}  // namespace CLI

namespace gallop::server {

struct ServerOptions {
  // host:port to listen on; port 0 picks a free one (printed at start). --listen.
  std::string listen = "127.0.0.1:50051";
  // SQLite database file (created with its folder), or ":memory:" for a throw-away one. --db.
  std::string db = "./var/gallop.db";
  // Requests that decode and analyse uploads at once (the rest wait); 0 = one per core.
  // --threads.
  int threads = 0;
  // --max-frames, --max-vertices, --max-message-bytes (one frame), --max-upload-bytes,
  // --max-voxels (frames x triangles).
  UploadLimits limits;
  // Limits across requests, against many or slow clients at once:
  // uploads (Ingest, Query by upload) in flight at once, >= 1; one more is RESOURCE_EXHAUSTED.
  // --max-concurrent-uploads.
  int max_concurrent_uploads = 32;
  // Bytes all uploads in flight hold together (frames plus decoded positions), >= 1; the frame
  // that would pass it is RESOURCE_EXHAUSTED. --max-buffered-bytes.
  int64_t max_buffered_bytes = int64_t{2} << 30;
  // Seconds an upload may go without a message before it is cancelled, > 0.
  // --upload-idle-timeout.
  double upload_idle_timeout_seconds = 30;
  // Threads gRPC runs calls on (a grpc::ResourceQuota), >= 4; further calls wait in gRPC's
  // queue (each stream still costs its connection's memory, bounded by the uploads' limits).
  // --max-server-threads.
  int max_server_threads = 128;
  // Seconds of silence on a connection before the server pings it; a client that does not
  // answer within 20 s is disconnected (its uploads end, storing nothing), >= 1.
  // --keepalive-time.
  double keepalive_seconds = 120;
  // Retrain automatically once the corpus has grown by this factor since the active model was
  // trained; 0 turns it off, otherwise > 1. --retrain-factor.
  double retrain_factor = 2;
  // The first model is trained automatically once this many animations are stored, >= 2; also
  // the smallest corpus TrainModel accepts. --min-train-animations.
  int min_train_animations = 2;
  // Model versions kept in the database, >= 1 (older ones and their labels are deleted when a
  // new one is stored; the active one is always kept). --keep-models.
  int keep_models = 3;
  // PEM certificate chain and private key; both or neither (then plaintext). --tls-cert,
  // --tls-key.
  std::string tls_cert;
  std::string tls_key;
  // On SIGTERM/SIGINT, in-flight requests get this long to finish before they are cancelled.
  // --shutdown-grace (seconds).
  double shutdown_grace_seconds = 10;
  // trace, debug, info, warn, error, critical or off. --log-level.
  std::string log_level = "info";
  // text or json (one JSON object per line, for log collectors). --log-format.
  std::string log_format = "text";
  // The analysis and model preset (core/method.h: "default" = "fused", "graphs" or "thesis"), and
  // KEY=VALUE overrides of single options in it (keys as MethodOptionKeys()). --method,
  // --method-option (repeatable).
  std::string method = "default";
  std::vector<std::string> method_options;
  // host:port of the Prometheus endpoint (GET /metrics, plain HTTP, no authentication); empty
  // (the default) serves none; port 0 picks a free one (logged). --metrics-listen.
  std::string metrics_listen;
  // Allow a --metrics-listen address reachable from other machines (not loopback).
  // --metrics-allow-remote.
  bool metrics_allow_remote = false;

  // Authentication (server/auth.h, server/auth_authenticator.h). --token-file: the callers'
  // token hashes, names and roles, reloaded on SIGHUP. --tls-client-ca: PEM roots that client
  // certificates must chain to (needs --tls-cert). --tls-client-role: the role of a caller known
  // by certificate only. --insecure: listen on a non-loopback address without TLS and callers'
  // credentials. --hash-token NAME ROLE: print the token file line of the token on stdin, exit.
  std::string token_file;
  std::string tls_client_ca;
  std::string tls_client_role = "reader";
  bool insecure = false;
  std::vector<std::string> hash_token;
};

// Registers every flag of ServerOptions on `app`, writing into `*options` (which must outlive
// the parse), with its environment variable and its default shown in --help.
void AddServerFlags(CLI::App* app, ServerOptions* options);

// INVALID_ARGUMENT naming the flag for a value out of range, a lone --tls-cert/--tls-key,
// --tls-client-ca without them, an unknown --tls-client-role, or a method or method option that
// does not resolve.
absl::Status ValidateServerOptions(const ServerOptions& options);

// The preset --method names with every --method-option applied; INVALID_ARGUMENT naming the
// flag for an unknown name or key, a value that does not parse, or analysis options out of range.
absl::StatusOr<MethodOptions> ResolveMethod(const ServerOptions& options);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_SERVER_OPTIONS_H_
