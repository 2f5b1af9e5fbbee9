#include "server/server_options.h"

#include <CLI/CLI.hpp>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "server/auth_flags.h"

namespace gallop::server {

void AddServerFlags(CLI::App* app, ServerOptions* o) {
  // CLI11 reads the file before the command line, so a flag given on both takes the command
  // line's value; a key that names no flag is an error, as an unknown flag is.
  app->set_config("--config", "",
                  "TOML file of flags, one `flag = value` per line without the dashes, e.g. "
                  "listen = \"127.0.0.1:50051\" (the command line wins)");
  app->allow_config_extras(CLI::config_extras_mode::error);
  app->add_option("--listen", o->listen, "host:port to listen on (port 0: any free port)")
      ->envname("GALLOP_LISTEN")
      ->capture_default_str();
  app->add_option("--db", o->db,
                  "SQLite database file, :memory:, or a PostgreSQL URI "
                  "(postgresql://user@host:port/db)")
      ->envname("GALLOP_DB")
      ->capture_default_str();
  app->add_option("--threads", o->threads, "uploads decoded and analysed at once (0: one per core)")
      ->envname("GALLOP_THREADS")
      ->capture_default_str();
  app->add_option("--max-frames", o->limits.max_frames, "frames per upload")
      ->envname("GALLOP_MAX_FRAMES")
      ->capture_default_str();
  app->add_option("--max-vertices", o->limits.max_vertices, "vertices per frame")
      ->envname("GALLOP_MAX_VERTICES")
      ->capture_default_str();
  app->add_option("--max-message-bytes", o->limits.max_frame_bytes,
                  "bytes of one stream message (one Draco frame)")
      ->envname("GALLOP_MAX_MESSAGE_BYTES")
      ->capture_default_str();
  app->add_option("--max-upload-bytes", o->limits.max_upload_bytes,
                  "bytes of all frames of one upload")
      ->envname("GALLOP_MAX_UPLOAD_BYTES")
      ->capture_default_str();
  app->add_option("--max-voxels", o->limits.max_voxels,
                  "frames x triangles of one upload (bounds the analysis memory, 8 bytes each)")
      ->envname("GALLOP_MAX_VOXELS")
      ->capture_default_str();
  app->add_option("--max-concurrent-uploads", o->max_concurrent_uploads,
                  "uploads (Ingest, Query by upload) in flight at once")
      ->envname("GALLOP_MAX_CONCURRENT_UPLOADS")
      ->capture_default_str();
  app->add_option("--max-buffered-bytes", o->max_buffered_bytes,
                  "bytes all uploads in flight hold together (frames + decoded positions)")
      ->envname("GALLOP_MAX_BUFFERED_BYTES")
      ->capture_default_str();
  app->add_option("--upload-idle-timeout", o->upload_idle_timeout_seconds,
                  "seconds an upload may send nothing before it is cancelled")
      ->envname("GALLOP_UPLOAD_IDLE_TIMEOUT")
      ->capture_default_str();
  app->add_option("--max-server-threads", o->max_server_threads,
                  "threads gRPC runs calls on; further calls wait for one")
      ->envname("GALLOP_MAX_SERVER_THREADS")
      ->capture_default_str();
  app->add_option("--keepalive-time", o->keepalive_seconds,
                  "seconds of silence before a connection is pinged (dropped 20 s later)")
      ->envname("GALLOP_KEEPALIVE_TIME")
      ->capture_default_str();
  app->add_option("--retrain-factor", o->retrain_factor,
                  "retrain once the corpus has grown by this factor (0: never)")
      ->envname("GALLOP_RETRAIN_FACTOR")
      ->capture_default_str();
  app->add_option("--min-train-animations", o->min_train_animations,
                  "stored animations needed before the first model trains")
      ->envname("GALLOP_MIN_TRAIN_ANIMATIONS")
      ->capture_default_str();
  app->add_option("--keep-models", o->keep_models, "model versions kept in the database (>= 1)")
      ->envname("GALLOP_KEEP_MODELS")
      ->capture_default_str();
  app->add_option("--tls-cert", o->tls_cert, "PEM certificate chain (with --tls-key)")
      ->envname("GALLOP_TLS_CERT");
  app->add_option("--tls-key", o->tls_key, "PEM private key (with --tls-cert)")
      ->envname("GALLOP_TLS_KEY");
  app->add_option("--shutdown-grace", o->shutdown_grace_seconds,
                  "seconds in-flight requests get to finish on SIGTERM")
      ->envname("GALLOP_SHUTDOWN_GRACE")
      ->capture_default_str();
  app->add_option("--log-level", o->log_level, "trace|debug|info|warn|error|critical|off")
      ->envname("GALLOP_LOG_LEVEL")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app->add_option("--log-format", o->log_format,
                  "text, or json: one object per line (time, level, logger, message)")
      ->envname("GALLOP_LOG_FORMAT")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app->add_option("--method", o->method,
                  "analysis and model preset: default (= fused), fused, graphs or thesis")
      ->envname("GALLOP_METHOD")
      ->capture_default_str();
  app->add_option("--method-option", o->method_options,
                  "KEY=VALUE override of one option of the preset (repeatable)");
  app->add_option("--metrics-listen", o->metrics_listen,
                  "host:port of a Prometheus endpoint, GET /metrics over plain HTTP (off unless "
                  "given; loopback only without --metrics-allow-remote)")
      ->envname("GALLOP_METRICS_LISTEN")
      ->type_name("HOST:PORT");
  app->add_flag("--metrics-allow-remote", o->metrics_allow_remote,
                "allow a --metrics-listen address other machines can reach")
      ->envname("GALLOP_METRICS_ALLOW_REMOTE");
  AddAuthFlags(app, o);
}

absl::StatusOr<MethodOptions> ResolveMethod(const ServerOptions& o) {
  absl::StatusOr<MethodOptions> method = MethodByName(o.method);
  if (!method.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--method: ", method.status().message()));
  }
  for (const std::string& option : o.method_options) {
    const absl::Status s = SetMethodOption(option, &*method);
    if (!s.ok()) return absl::InvalidArgumentError(absl::StrCat("--method-option: ", s.message()));
  }
  // rest_frame is checked per upload, against its frame count.
  const absl::Status s =
      ValidateAnalysisOptions(method->analysis, method->analysis.strain.rest_frame + 1);
  if (!s.ok()) return absl::InvalidArgumentError(absl::StrCat("--method-option: ", s.message()));
  if (absl::Status score = ValidateMethodScore(*method); !score.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--method-option: ", score.message()));
  }
  return method;
}

absl::Status ValidateServerOptions(const ServerOptions& o) {
  const auto bad = [](const char* flag, auto value, const char* expected) {
    return absl::InvalidArgumentError(absl::StrCat(flag, " is ", value, ", expected ", expected));
  };
  if (o.listen.empty()) return absl::InvalidArgumentError("--listen is empty");
  if (o.db.empty()) return absl::InvalidArgumentError("--db is empty");
  if (o.threads < 0) return bad("--threads", o.threads, ">= 0");
  if (o.limits.max_frames < 2) return bad("--max-frames", o.limits.max_frames, ">= 2");
  if (o.limits.max_vertices < 3) return bad("--max-vertices", o.limits.max_vertices, ">= 3");
  // gRPC counts message sizes in int; leave room for the message envelope.
  if (o.limits.max_frame_bytes < 1 || o.limits.max_frame_bytes > (int64_t{1} << 30)) {
    return bad("--max-message-bytes", o.limits.max_frame_bytes, "1..1073741824");
  }
  if (o.limits.max_upload_bytes < 1) {
    return bad("--max-upload-bytes", o.limits.max_upload_bytes, ">= 1");
  }
  if (o.limits.max_voxels < 1) return bad("--max-voxels", o.limits.max_voxels, ">= 1");
  if (o.max_concurrent_uploads < 1) {
    return bad("--max-concurrent-uploads", o.max_concurrent_uploads, ">= 1");
  }
  if (o.max_buffered_bytes < 1) return bad("--max-buffered-bytes", o.max_buffered_bytes, ">= 1");
  if (!std::isfinite(o.upload_idle_timeout_seconds) || !(o.upload_idle_timeout_seconds > 0)) {
    return bad("--upload-idle-timeout", o.upload_idle_timeout_seconds, "a number of seconds > 0");
  }
  if (o.max_server_threads < 4) return bad("--max-server-threads", o.max_server_threads, ">= 4");
  if (!std::isfinite(o.keepalive_seconds) || !(o.keepalive_seconds >= 1)) {
    return bad("--keepalive-time", o.keepalive_seconds, "a number of seconds >= 1");
  }
  if (!std::isfinite(o.retrain_factor) || !(o.retrain_factor == 0 || o.retrain_factor > 1)) {
    return bad("--retrain-factor", o.retrain_factor, "0 (off) or a number > 1");
  }
  if (o.min_train_animations < 2) {
    return bad("--min-train-animations", o.min_train_animations, ">= 2");
  }
  if (o.keep_models < 1) return bad("--keep-models", o.keep_models, ">= 1");
  if (o.tls_cert.empty() != o.tls_key.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key must be given together");
  }
  if (absl::Status s = ValidateAuthFlags(o); !s.ok()) return s;
  if (!std::isfinite(o.shutdown_grace_seconds) || o.shutdown_grace_seconds < 0) {
    return bad("--shutdown-grace", o.shutdown_grace_seconds, "a number of seconds >= 0");
  }
  return ResolveMethod(o).status();
}

}  // namespace gallop::server
