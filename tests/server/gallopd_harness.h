// Test and benchmark harness around the real gallopd binary: start it as a subprocess on a free
// loopback port, read the bound address from its stdout, wait for the health service to say
// SERVING, talk to it through the generated stubs, and stop it with SIGTERM (only the process
// it started, by pid), or kill it with SIGKILL to simulate a crash. Also: the synthetic upload
// set the tests ingest, read-only views of a server's SQLite file (row counts, to check that a
// failed request changed nothing; any query, e.g. PRAGMA integrity_check), and test
// certificates made with the openssl command line. Includes the matchers for grpc::Status
// (tests/server/grpc_status_matchers.h) that the RPCs below return.
#ifndef GALLOP_TESTS_SERVER_GALLOPD_HARNESS_H_
#define GALLOP_TESTS_SERVER_GALLOPD_HARNESS_H_

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/synthetic/library.h"
#include "gallop/v1/gallop.grpc.pb.h"
#include "google/rpc/error_details.pb.h"
#include "tests/server/grpc_status_matchers.h"
#include "tests/test_support.h"

namespace gallop::testing {

// What a test client presents: a bearer token (metadata "authorization: Bearer <token>") and a
// TLS client certificate, each optional.
struct ClientIdentity {
  std::string bearer_token;
  std::string tls_cert_pem;
  std::string tls_key_pem;
};

struct GallopdOptions {
  // --listen value. A wildcard host (0.0.0.0, [::]) is dialled as 127.0.0.1.
  std::string listen = "127.0.0.1:0";
  // --db value: a file path or ":memory:".
  std::string db = ":memory:";
  // Further flags, e.g. {"--min-train-animations=12"}.
  std::vector<std::string> args;
  // How long to wait for the address line and for SERVING.
  int start_timeout_seconds = 60;
  // PEM root certificate to trust; non-empty makes every channel TLS (the server then needs
  // --tls-cert/--tls-key in `args`). The certificate must name "localhost".
  std::string tls_root_pem;
  // RLIMIT_FSIZE of the server in bytes, set by prlimit(1) before it execs gallopd (same pid);
  // 0 leaves the limit as inherited.
  int64_t file_size_limit_bytes = 0;
  // What NewChannel(), NewStub() and the start-up health check present.
  ClientIdentity identity;
  // Start() returns once health is SERVING; false: as soon as the address line is printed.
  bool wait_until_serving = true;
};

// The google.rpc.ErrorInfo among `status`' error details (gallopd's grpc-status-details-bin
// trailer); an empty one (reason "") when there is none.
google::rpc::ErrorInfo ErrorInfoOf(const grpc::Status& status);
// The fields of the google.rpc.BadRequest among `status`' error details, in order; empty when
// there is none.
std::vector<std::string> BadRequestFieldsOf(const grpc::Status& status);

class GallopdProcess {
 public:
  // Starts the binary at `binary` (--listen options.listen plus options). On failure returns null
  // and sets *error (with the server's stderr when it printed any).
  static std::unique_ptr<GallopdProcess> Start(const std::filesystem::path& binary,
                                               const GallopdOptions& options, std::string* error);
  // Kills the process (SIGKILL) when Stop() was not called.
  ~GallopdProcess();
  GallopdProcess(const GallopdProcess&) = delete;
  GallopdProcess& operator=(const GallopdProcess&) = delete;

  // Sends SIGTERM and waits up to `timeout_seconds` for the exit. Returns the exit code, 128 +
  // the signal when it died of one, or -1 when it had to be killed after the timeout.
  int Stop(int timeout_seconds = 60);

  pid_t pid() const { return pid_; }
  // Where to dial: the bound address, 127.0.0.1 for a wildcard host.
  const std::string& address() const { return address_; }
  std::unique_ptr<v1::Motion::Stub> NewStub() const;
  std::unique_ptr<v1::Motion::Stub> NewStub(const ClientIdentity& identity) const;
  // A new channel to the server (TLS when the options said so) presenting the options'
  // identity, or `identity`.
  std::shared_ptr<grpc::Channel> NewChannel() const;
  std::shared_ptr<grpc::Channel> NewChannel(const ClientIdentity& identity) const;
  // The health service's answer for the whole server: 1 SERVING, 2 NOT_SERVING, -1 on error.
  int Health() const;
  int Health(const ClientIdentity& identity) const;
  // The health service's answer for `service` (e.g. "gallop.v1.Motion"), as Health().
  int ServiceHealth(const std::string& service) const;
  // Waits up to `timeout_seconds` for health SERVING; false (with the log in *error) if not.
  bool WaitUntilServing(int timeout_seconds, std::string* error);
  // Service names the reflection service lists; empty on error.
  std::vector<std::string> ReflectedServices() const;
  // Whether the reflection service can describe `symbol` (a service or message name) with the
  // file that defines it.
  bool ReflectionDescribes(const std::string& symbol) const;
  // VmHWM of the process in kB (peak resident memory), -1 when /proc does not tell.
  int64_t PeakRssKb() const;
  // CPU time (user + system) the server has used so far, in ms (from /proc/PID/stat).
  double CpuMs() const;
  // Everything the server wrote to stderr so far.
  std::string Log() const;
  // Kills the process with SIGKILL (a crash: no shutdown code runs) and reaps it. Returns 128 +
  // the signal it died of (137 when the SIGKILL did it), or -1 when it was already stopped.
  int Kill();
  // Resident memory, threads and open file descriptors now (/proc/PID/status, /proc/PID/fd);
  // fields are -1 when /proc does not tell.
  struct Resources {
    int64_t rss_kb = -1;
    int threads = -1;
    int open_fds = -1;
  };
  Resources SampleResources() const;

 private:
  GallopdProcess() = default;

  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  bool stopped_ = false;
  std::string address_;
  std::string tls_root_pem_;
  ClientIdentity identity_;
  std::unique_ptr<TempDir> log_dir_;
  std::filesystem::path log_path_;
  std::shared_ptr<grpc::Channel> channel_;
};

// A certificate and its private key, as PEM files and their contents.
struct TestCertificate {
  std::filesystem::path cert_path;
  std::filesystem::path key_path;
  std::string cert_pem;
  std::string key_pem;
};

// A self-signed certificate authority with common name `name` (P-256, valid 2 days), written
// to dir/name.pem and dir/name.key by the openssl command line. False and *error on failure.
bool MakeTestCa(const std::filesystem::path& dir, const std::string& name, TestCertificate* ca,
                std::string* error);

// A certificate for `common_name` signed by `ca` (not a CA itself; subjectAltName localhost and
// 127.0.0.1, so it serves as a server or a client certificate), written to dir/common_name.*.
bool IssueTestCertificate(const TestCertificate& ca, const std::filesystem::path& dir,
                          const std::string& common_name, TestCertificate* certificate,
                          std::string* error);

// The contents of a file, or "" when it cannot be read.
std::string ReadFileOrEmpty(const std::filesystem::path& path);

// Rows per table of the SQLite file at `db`, read through a read-only connection (WAL readers
// see the last committed state). Empty map on error.
std::map<std::string, int64_t> CountRowsReadOnly(const std::filesystem::path& db);

// One synthetic animation as the tests upload it.
struct SyntheticUpload {
  std::string name;
  std::string body;
  std::string motion;
  int num_vertices = 0;
  int num_triangles = 0;
  // EncodeDracoFrames() with default options.
  std::vector<std::string> frames;
};

// The library of `options`, encoded; deterministic.
std::vector<SyntheticUpload> EncodeSyntheticLibrary(const synthetic::LibraryOptions& options);

// The small library most integration tests use: bodies pony, greyhound and giraffe, motions
// walk, gallop, jump and head nod, 16 frames (12 animations). Built once per process.
const std::vector<SyntheticUpload>& SmallLibrary();

// Streams header + frames to Ingest. `frames` may be any byte strings.
grpc::Status IngestFrames(v1::Motion::Stub& stub, const std::string& name,
                          const std::vector<std::string>& tags,
                          const std::vector<std::string>& frames, v1::IngestResponse* response);
// Streams `messages` as they are to Ingest (for framing errors).
grpc::Status IngestMessages(v1::Motion::Stub& stub, const std::vector<v1::IngestRequest>& messages,
                            v1::IngestResponse* response);
// TrainModel (with `request`) read to its end, retried every 200 ms while another training
// holds it (ABORTED), at most 100 times.
grpc::Status TrainModelToEnd(v1::Motion::Stub& stub,
                             const v1::TrainModelRequest& request = v1::TrainModelRequest());
// Query by a stored id (no deadline unless `deadline_seconds` > 0).
grpc::Status QueryById(v1::Motion::Stub& stub, int64_t id, int top_k, v1::QueryResponse* response,
                       v1::Aligner aligner = v1::ALIGNER_SMITH_WATERMAN);
// Query with an uploaded animation.
grpc::Status QueryUpload(v1::Motion::Stub& stub, const std::vector<std::string>& frames, int top_k,
                         v1::QueryResponse* response);
// Streams `messages` as they are to Query.
grpc::Status QueryMessages(v1::Motion::Stub& stub, const std::vector<v1::QueryRequest>& messages,
                           v1::QueryResponse* response);

// The first column of every row `sql` returns from the SQLite file at `db`, as text (NULL reads
// ""), through a read-only connection; e.g. "PRAGMA integrity_check" gives {"ok"} for a sound
// file. An error (the message names the call) when the file cannot be opened or the statement
// fails.
absl::StatusOr<std::vector<std::string>> QueryColumnReadOnly(const std::filesystem::path& db,
                                                             const std::string& sql);

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_SERVER_GALLOPD_HARNESS_H_
