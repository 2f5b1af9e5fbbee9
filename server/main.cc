// gallopd: the Gallop motion search server. Opens the database, loads the active model and its
// label index, serves gallop.v1.Motion plus the standard health service and server reflection,
// and prints "gallopd listening on HOST:PORT" on stdout as soon as the port is open (logs go to
// stderr); until stored analyses are checked against the method and the model is loaded, health
// (the server's and gallop.v1.Motion's) is NOT_SERVING and rpcs answer UNAVAILABLE. SIGTERM or
// SIGINT: health turns NOT_SERVING, no new calls are accepted, in-flight ones get --shutdown-grace
// seconds, background training stops, the database is closed (its WAL checkpointed), and the
// process exits 0. One edit-distance pass of a training cannot be interrupted and may hold the exit
// up; a watchdog ends the process with exit code 2 once the grace plus 30 s has passed (SQLite's
// WAL keeps every committed write either way). SIGHUP re-reads --token-file (a file that does not
// parse leaves the loaded tokens in force). A non-loopback --listen without TLS and caller
// credentials, and without --insecure, exits 2, as does a non-loopback --metrics-listen without
// --metrics-allow-remote and any flag that does not parse or lies out of its range.
// --metrics-listen serves Prometheus metrics (server/metrics.h) from before the port opens.
// --version prints the version.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <pthread.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "core/io/file_util.h"
#include "core/openmp_wait_policy.h"
#include "core/status_macros.h"
#include "server/allocator_reuse.h"
#include "server/auth_flags.h"
#include "server/auth_service.h"
#include "server/change_follower.h"
#include "server/cpu_budget.h"
#include "server/logging.h"
#include "server/metrics.h"
#include "server/metrics_endpoint.h"
#include "server/model_manager.h"
#include "server/motion_service.h"
#include "server/readiness_gate.h"
#include "server/server_options.h"
#include "server/stored_analysis.h"
#include "spdlog/sinks/stdout_color_sinks.h"
#include "spdlog/spdlog.h"
#include "storage/open_store.h"
#include "storage/postgres_store.h"

namespace {

using gallop::server::ServerOptions;

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(const ServerOptions& o) {
  if (o.tls_cert.empty()) return grpc::InsecureServerCredentials();
  absl::StatusOr<std::string> cert = gallop::ReadFileToString(o.tls_cert);
  if (!cert.ok()) return cert.status();
  absl::StatusOr<std::string> key = gallop::ReadFileToString(o.tls_key);
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back({*key, *cert});
  if (!o.tls_client_ca.empty()) {
    absl::StatusOr<std::string> client_ca = gallop::ReadFileToString(o.tls_client_ca);
    if (!client_ca.ok()) return client_ca.status();
    ssl.pem_root_certs = *client_ca;
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(ssl);
}

// The listen address with its port replaced by the one gRPC bound ("127.0.0.1:0" -> ":41237").
std::string BoundAddress(const std::string& listen, int port) {
  const size_t colon = listen.rfind(':');
  if (colon == std::string::npos) return absl::StrCat(listen, ":", port);
  return absl::StrCat(listen.substr(0, colon), ":", port);
}

// Threads and keepalive (ServerOptions). Without a thread quota the synchronous server starts a
// thread per call in flight, so idle streams alone could exhaust the process.
void ApplyConnectionLimits(const ServerOptions& o, grpc::ServerBuilder* builder) {
  grpc::ResourceQuota quota("gallopd");
  quota.SetMaxThreads(o.max_server_threads);
  builder->SetResourceQuota(quota);
  const int keepalive_ms = static_cast<int>(std::min(o.keepalive_seconds * 1000, 1e9));
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, keepalive_ms);
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20'000);
  // Clients may ping a quiet connection as often as every 10 s, and need no call in flight.
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10'000);
}

constexpr int kWatchdogSlackSeconds = 30;
// A flag that does not parse or a value out of its range; other failures to start exit 1.
constexpr int kExitUsageError = 2;

int Fail(const absl::Status& status) {
  spdlog::critical("{}", status.ToString());
  return 1;
}

// --hash-token: the token file line for the token on stdin, on stdout.
int PrintHashTokenLine(const ServerOptions& o) {
  std::ostringstream token;
  token << std::cin.rdbuf();
  absl::StatusOr<std::string> line = gallop::server::HashTokenLine(o.hash_token, token.str());
  if (!line.ok()) return Fail(line.status());
  std::printf("%s\n", line->c_str());
  return 0;
}

void ReloadTokens(gallop::server::Authenticator& authenticator, const ServerOptions& o) {
  if (o.token_file.empty()) {
    spdlog::info("SIGHUP received: no --token-file to reload");
  } else if (absl::Status s = authenticator.Reload(); s.ok()) {
    spdlog::info("SIGHUP received: {} reloaded ({} tokens)", o.token_file,
                 authenticator.num_tokens());
  } else {
    spdlog::error("SIGHUP received: {}; the {} tokens loaded before stay in force", s.ToString(),
                  authenticator.num_tokens());
  }
}

// The signals gallopd takes synchronously with sigwait: SIGTERM and SIGINT stop it, SIGHUP
// reloads the tokens.
sigset_t ControlSignals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  return signals;
}

// False, after logging why, for options out of their ranges and for a listen address exposed
// without protection; gallopd then exits kExitUsageError.
bool UsageIsValid(const ServerOptions& options) {
  if (absl::Status s = gallop::server::ValidateServerOptions(options); !s.ok()) {
    Fail(s);
    return false;
  }
  for (const absl::Status& s : {gallop::server::CheckListenExposure(options),
                                gallop::server::CheckMetricsExposure(options)}) {
    if (!s.ok()) {
      spdlog::critical("{}", std::string(s.message()));
      return false;
    }
  }
  return true;
}

// Opens --db (an SQLite path or a postgresql:// URI; creating or migrating it) and logs its
// schema version.
absl::StatusOr<std::unique_ptr<gallop::storage::Store>> OpenStore(const ServerOptions& o) {
  GALLOP_ASSIGN_OR_RETURN(gallop::storage::OpenedStore opened, gallop::storage::OpenStore(o.db));
  spdlog::info("{} database {} open (schema version {})", opened.backend, opened.display_name,
               opened.schema_version);
  return std::move(opened.store);
}

// Re-analyses the stored animations analysed under another method than `method`, since two kinds
// of graphs in one cluster model would not compare; logs progress, the animations that could not
// be re-analysed and, when any was, that the model will be retrained.
absl::StatusOr<gallop::server::ReanalysisReport> ReanalyseUnderMethod(
    gallop::storage::Store* store, const gallop::MethodOptions& method) {
  GALLOP_ASSIGN_OR_RETURN(
      gallop::server::ReanalysisReport reanalysis,
      gallop::server::ReanalyseStale(store, method, [&method](int64_t done, int64_t total) {
        if (done % 100 == 0 || done == total) {
          spdlog::info("checked {}/{} stored analyses against method {}", done, total, method.name);
        }
      }));
  for (const absl::Status& failure : reanalysis.failed) {
    spdlog::error("{}; it keeps its analysis of the earlier method", failure.ToString());
  }
  if (!reanalysis.reanalysed.empty()) {
    spdlog::warn(
        "{} of {} stored animations were analysed under another method: re-analysed; "
        "the active model is retrained in the background",
        reanalysis.reanalysed.size(), reanalysis.checked);
  }
  return reanalysis;
}

// Loads the active model and its label index (retraining in the background when
// `retrain_at_start`) and logs what it serves.
absl::StatusOr<std::unique_ptr<gallop::server::ModelManager>> StartModels(
    gallop::storage::Store* store, const ServerOptions& o, const gallop::MethodOptions& method,
    bool retrain_at_start) {
  gallop::server::ModelManagerOptions model_options;
  model_options.retrain_at_start = retrain_at_start;
  model_options.min_train_animations = o.min_train_animations;
  model_options.retrain_factor = o.retrain_factor;
  model_options.keep_models = o.keep_models;
  model_options.model_base = method.model;
  model_options.method_name = method.name;
  model_options.default_params.num_clusters = method.model.num_clusters;
  model_options.default_params.pca_variance = method.model.pca_variance;
  model_options.default_params.max_prototypes = method.model.max_prototypes;
  model_options.default_params.seed = method.model.seed;
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<gallop::server::ModelManager> models,
                          gallop::server::ModelManager::Create(store, model_options));
  const auto state = models->state();
  spdlog::info("{} stored animations; model version {} ({} indexed label sequences)",
               models->corpus_size(), state->version, state->index->size());
  return models;
}

// The service's limits and method from the flags; --threads 0 gives one analysis slot per core
// the process may use (its affinity mask and its cgroup's CPU quota: a container's --cpus).
gallop::server::ServiceOptions ServiceOptionsFor(const ServerOptions& o,
                                                 const gallop::MethodOptions& method) {
  const int cores = gallop::server::AvailableCores();
  gallop::server::ServiceOptions service_options;
  service_options.limits = o.limits;
  service_options.method = method;
  service_options.compute_slots = o.threads > 0 ? o.threads : cores;
  service_options.search_threads = std::min(2, cores);
  service_options.max_concurrent_uploads = o.max_concurrent_uploads;
  service_options.max_buffered_bytes = o.max_buffered_bytes;
  service_options.upload_idle_timeout = absl::Seconds(o.upload_idle_timeout_seconds);
  return service_options;
}

// Starts a server for `service` (plus health and reflection) on --listen; `port` gets the port
// bound. UNAVAILABLE when it cannot listen.
absl::StatusOr<std::unique_ptr<grpc::Server>> BuildServer(
    const ServerOptions& o, const std::shared_ptr<grpc::ServerCredentials>& credentials,
    grpc::Service* service, int* port) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(o.listen, credentials, port);
  builder.RegisterService(service);
  // The per-frame limit is enforced with a precise message by the service; gRPC's own limit
  // only has to let such a frame and its envelope through.
  builder.SetMaxReceiveMessageSize(
      static_cast<int>(std::min<int64_t>(o.limits.max_frame_bytes + (64 << 10), INT_MAX)));
  ApplyConnectionLimits(o, &builder);
  // gRPC sets SO_REUSEPORT by default, which lets a second gallopd bind a port one already
  // serves and silently take half its connections; a port in use must be an error.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || *port == 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", o.listen));
  }
  return server;
}

// Prints "gallopd listening on HOST:PORT" on stdout, the line clients and scripts wait for: the
// port is open; health tells when the service serves.
void AnnounceListening(const ServerOptions& o, int port) {
  const std::string address = BoundAddress(o.listen, port);
  std::printf("gallopd listening on %s\n", address.c_str());
  std::fflush(stdout);
  spdlog::info("listening on {} ({}); starting", address, o.tls_cert.empty() ? "plaintext" : "TLS");
}

// The --metrics-listen endpoint (none when the flag is empty), listening once this returns; logs
// "metrics listening on HOST:PORT".
absl::StatusOr<std::unique_ptr<gallop::server::MetricsEndpoint>> StartMetrics(
    const ServerOptions& o, const std::shared_ptr<gallop::server::ServerMetrics>& metrics) {
  if (o.metrics_listen.empty()) return nullptr;
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<gallop::server::MetricsEndpoint> endpoint,
                          gallop::server::MetricsEndpoint::Start(o.metrics_listen, metrics));
  spdlog::info("metrics listening on {} (GET /metrics)",
               BoundAddress(o.metrics_listen, endpoint->port()));
  return endpoint;
}

// Health of the server as a whole ("") and of gallop.v1.Motion.
void SetMotionServing(grpc::Server& server, bool serving) {
  grpc::HealthCheckServiceInterface* health = server.GetHealthCheckService();
  health->SetServingStatus(serving);
  health->SetServingStatus(gallop::v1::Motion::service_full_name(), serving);
}

// Logs how the server runs, once it serves.
void LogServing(const ServerOptions& o, const gallop::server::ServiceOptions& service_options,
                const gallop::MethodOptions& method) {
  spdlog::info("serving ({} analysis slots, {} search threads; method {})",
               service_options.compute_slots, service_options.search_threads, method.name);
  spdlog::debug("method options: {}", gallop::DescribeMethod(method));
  spdlog::info("{}", gallop::server::DescribeAuthentication(o));
}

// Reloads the tokens on each SIGHUP until SIGTERM or SIGINT, which it returns.
int ServeUntilSignal(const ServerOptions& o, gallop::server::Authenticator& authenticator) {
  const sigset_t signals = ControlSignals();
  int signal_number = 0;
  while (sigwait(&signals, &signal_number) == 0 && signal_number == SIGHUP) {
    ReloadTokens(authenticator, o);
  }
  return signal_number;
}

// Ends the process with exit code 2 once the grace plus kWatchdogSlackSeconds has passed, should
// the shutdown not have finished by then.
void StartShutdownWatchdog(double grace_seconds) {
  std::thread([grace = grace_seconds] {
    std::this_thread::sleep_for(
        std::chrono::milliseconds(static_cast<int64_t>((grace + kWatchdogSlackSeconds) * 1000)));
    spdlog::error("shutdown did not finish within the grace plus {} s; exiting without waiting",
                  kWatchdogSlackSeconds);
    spdlog::shutdown();
    std::_Exit(2);
  }).detach();
}

// After `signal_number`: health NOT_SERVING, no new calls, in-flight ones get the grace; then
// background training stops and the database is closed (its WAL checkpointed).
void ShutDown(int signal_number, const ServerOptions& o, grpc::Server& server,
              std::unique_ptr<gallop::server::ChangeFollower>& follower,
              std::unique_ptr<gallop::server::ModelManager>& models,
              std::unique_ptr<gallop::storage::Store>& store) {
  spdlog::info("{} received: shutting down (grace {} s)",
               signal_number == SIGTERM ? "SIGTERM" : "SIGINT", o.shutdown_grace_seconds);
  StartShutdownWatchdog(o.shutdown_grace_seconds);
  server.GetHealthCheckService()->SetServingStatus(false);
  server.Shutdown(std::chrono::system_clock::now() +
                  std::chrono::milliseconds(static_cast<int64_t>(o.shutdown_grace_seconds * 1000)));
  server.Wait();
  spdlog::debug("no more calls in flight");
  if (follower != nullptr) follower->Stop();
  follower.reset();
  models->Stop();
  models.reset();
  if (absl::Status closed = store->Close(); !closed.ok()) spdlog::warn("{}", closed.ToString());
  store.reset();
  spdlog::info("stopped");
}

// Everything after the flags: opens the store, re-analyses stale analyses, starts the models,
// builds the server, serves until SIGTERM or SIGINT and shuts down. The process's exit code:
// 0 after a clean shutdown, 1 (after logging why) when it cannot start.
int RunServer(const ServerOptions& options) {
  absl::StatusOr<std::unique_ptr<gallop::server::Authenticator>> authenticator =
      gallop::server::Authenticator::Create(gallop::server::AuthOptionsFromFlags(options));
  if (!authenticator.ok()) return Fail(authenticator.status());
  absl::StatusOr<gallop::MethodOptions> method = gallop::server::ResolveMethod(options);
  if (!method.ok()) return Fail(method.status());
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials = Credentials(options);
  if (!credentials.ok()) return Fail(credentials.status());

  // The metrics outlive everything below; their scrape-time gauges read the service and the
  // models only between SetServingGauges and the shutdown.
  const auto metrics = std::make_shared<gallop::server::ServerMetrics>(
      GALLOP_VERSION, absl::ToDoubleSeconds(absl::Now() - absl::UnixEpoch()));
  absl::StatusOr<std::unique_ptr<gallop::server::MetricsEndpoint>> metrics_endpoint =
      StartMetrics(options, metrics);
  if (!metrics_endpoint.ok()) return Fail(metrics_endpoint.status());

  // The port opens first, with every rpc answering UNAVAILABLE and health NOT_SERVING until the
  // stored analyses are checked and the model is loaded.
  gallop::server::ReadinessGate gate;
  std::optional<gallop::server::MotionServiceImpl> service;
  std::optional<gallop::server::AuthorizingService> authorized;
  std::unique_ptr<gallop::storage::Store> store;
  std::unique_ptr<gallop::server::ModelManager> models;
  std::unique_ptr<gallop::server::ChangeFollower> follower;
  int port = 0;
  absl::StatusOr<std::unique_ptr<grpc::Server>> server =
      BuildServer(options, *credentials, &gate, &port);
  if (!server.ok()) return Fail(server.status());
  SetMotionServing(**server, false);
  AnnounceListening(options, port);

  gate.SetStage("opening the database");
  absl::StatusOr<std::unique_ptr<gallop::storage::Store>> opened = OpenStore(options);
  if (!opened.ok()) return Fail(opened.status());
  store = std::move(*opened);
  gate.SetStage("checking stored analyses against the method");
  absl::StatusOr<gallop::server::ReanalysisReport> reanalysis =
      ReanalyseUnderMethod(store.get(), *method);
  if (!reanalysis.ok()) return Fail(reanalysis.status());
  gate.SetStage("loading the model");
  absl::StatusOr<std::unique_ptr<gallop::server::ModelManager>> started =
      StartModels(store.get(), options, *method, !reanalysis->reanalysed.empty());
  if (!started.ok()) return Fail(started.status());
  models = std::move(*started);
  if (gallop::storage::IsPostgresUri(options.db)) {
    // Other replicas may share the database: follow what they commit.
    absl::StatusOr<std::unique_ptr<gallop::server::ChangeFollower>> following =
        gallop::server::ChangeFollower::Start(models.get(), {.uri = options.db});
    if (!following.ok()) return Fail(following.status());
    follower = std::move(*following);
  }

  gallop::server::ServiceOptions service_options = ServiceOptionsFor(options, *method);
  service_options.metrics = metrics.get();
  service.emplace(store.get(), models.get(), service_options);
  metrics->SetServingGauges([&service, &models] {
    return gallop::server::ServingGauges{
        .compute_slots_in_use = service->compute_slots_in_use(),
        .compute_slots = service->compute_slots(),
        .animations_stored = models->corpus_size(),
        .model_version = models->state()->version,
    };
  });
  authorized.emplace(&*service, authenticator->get());
  gate.Open(gallop::server::AuthenticatesCallers(options)
                ? static_cast<gallop::v1::Motion::Service*>(&*authorized)
                : &*service);
  SetMotionServing(**server, true);
  LogServing(options, service_options, *method);

  const int signal_number = ServeUntilSignal(options, **authenticator);
  // The gauges read the service and the models, which ShutDown ends.
  metrics->SetServingGauges(nullptr);
  ShutDown(signal_number, options, **server, follower, models, store);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Before anything else: it may re-execute the binary (core/openmp_wait_policy.h).
  gallop::UsePassiveOpenMpWaitPolicy(argv);
  gallop::server::ReuseFreedAnalysisBuffers(gallop::server::AvailableCores());
  // Termination signals are blocked in every thread (threads inherit the mask, so this comes
  // first) and taken synchronously by sigwait in ServeUntilSignal, outside any signal handler.
  const sigset_t signals = ControlSignals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  // Past the file size limit (ulimit -f) a write then fails with EFBIG, which the store reports
  // as a full disk, instead of SIGXFSZ killing the process.
  signal(SIGXFSZ, SIG_IGN);

  CLI::App app{"gallopd: the Gallop motion search server (gRPC service gallop.v1.Motion)"};
  ServerOptions options;
  gallop::server::AddServerFlags(&app, &options);
  app.set_version_flag("--version", "gallopd " GALLOP_VERSION);
  // Usage errors (an unknown flag, a value out of its set) exit 2, as gallop's do.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsageError;
  }
  gallop::server::SetUpLogging(options.log_level, options.log_format);

  if (!options.hash_token.empty()) return PrintHashTokenLine(options);
  if (!UsageIsValid(options)) return kExitUsageError;
  return RunServer(options);
}
