#include "tests/server/gallopd_harness.h"

#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "client/remote/connection.h"
#include "core/io/draco_frames.h"
#include "core/synthetic/quadruped.h"
#include "google/rpc/status.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"

extern char** environ;

namespace gallop::testing {
namespace {

constexpr char kAddressLine[] = "gallopd listening on ";

std::chrono::system_clock::time_point SecondsFromNow(double seconds) {
  return std::chrono::system_clock::now() +
         std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
}

// A bound "host:port" as a client dials it: a wildcard host becomes 127.0.0.1.
std::string DialAddress(const std::string& bound) {
  const size_t colon = bound.rfind(':');
  if (colon == std::string::npos) return bound;
  const std::string host = bound.substr(0, colon);
  if (host == "0.0.0.0" || host == "[::]" || host.empty()) {
    return "127.0.0.1" + bound.substr(colon);
  }
  return bound;
}

// Runs `openssl args...` in `dir`; false and *error (with its stderr) when it fails.
bool RunOpenssl(const std::filesystem::path& dir, const std::vector<std::string>& args,
                std::string* error) {
  const CommandResult r =
      RunCommand("openssl", args, dir, "cd " + ShellQuote(dir.string()) + " &&");
  if (r.exit_code == 0) return true;
  *error =
      "openssl " + args.front() + " failed (exit " + std::to_string(r.exit_code) + "): " + r.err;
  return false;
}

bool ReadCertificate(const std::filesystem::path& dir, const std::string& name,
                     TestCertificate* out, std::string* error) {
  out->cert_path = dir / (name + ".pem");
  out->key_path = dir / (name + ".key");
  out->cert_pem = ReadFileOrEmpty(out->cert_path);
  out->key_pem = ReadFileOrEmpty(out->key_path);
  if (out->cert_pem.empty() || out->key_pem.empty()) {
    *error = "openssl wrote no " + out->cert_path.string() + " or " + out->key_path.string();
    return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<GallopdProcess> GallopdProcess::Start(const std::filesystem::path& binary,
                                                      const GallopdOptions& options,
                                                      std::string* error) {
  std::unique_ptr<GallopdProcess> p(new GallopdProcess());
  p->log_dir_ = std::make_unique<TempDir>();
  p->log_path_ = p->log_dir_->path() / "gallopd.log";

  int out[2];
  if (pipe2(out, O_CLOEXEC) != 0) {
    *error = "pipe() failed";
    return nullptr;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  posix_spawn_file_actions_addclose(&actions, out[1]);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, p->log_path_.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> args = {binary.string(), "--listen", options.listen, "--db", options.db};
  args.insert(args.end(), options.args.begin(), options.args.end());
  if (options.file_size_limit_bytes > 0) {
    const std::string limit = "--fsize=" + std::to_string(options.file_size_limit_bytes);
    args.insert(args.begin(), {"/usr/bin/prlimit", limit, "--"});
  }
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int spawned = posix_spawn(&p->pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  if (spawned != 0) {
    close(out[0]);
    *error = "posix_spawn(" + binary.string() + ") failed";
    p->pid_ = -1;
    return nullptr;
  }
  p->stdout_fd_ = out[0];

  // The address line, with a deadline (the server may be slow to start under sanitizers).
  std::string line;
  const auto deadline = SecondsFromNow(options.start_timeout_seconds);
  while (line.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::system_clock::now());
    if (left.count() <= 0) {
      *error = "no address line within the start timeout; log:\n" + p->Log();
      return nullptr;
    }
    pollfd fd{p->stdout_fd_, POLLIN, 0};
    if (poll(&fd, 1, static_cast<int>(std::min<int64_t>(left.count(), 200))) <= 0) continue;
    char buffer[256];
    const ssize_t n = read(p->stdout_fd_, buffer, sizeof(buffer));
    if (n <= 0) {
      *error = "gallopd exited before printing its address; log:\n" + p->Log();
      return nullptr;
    }
    line.append(buffer, static_cast<size_t>(n));
  }
  line.resize(line.find('\n'));
  if (line.rfind(kAddressLine, 0) != 0) {
    *error = "unexpected first line '" + line + "'";
    return nullptr;
  }
  p->address_ = DialAddress(line.substr(sizeof(kAddressLine) - 1));
  p->tls_root_pem_ = options.tls_root_pem;
  p->identity_ = options.identity;
  p->channel_ = p->NewChannel();
  if (options.wait_until_serving && !p->WaitUntilServing(options.start_timeout_seconds, error)) {
    return nullptr;
  }
  return p;
}

bool GallopdProcess::WaitUntilServing(int timeout_seconds, std::string* error) {
  const auto deadline = SecondsFromNow(timeout_seconds);
  while (std::chrono::system_clock::now() < deadline) {
    if (Health() == 1) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  *error = "health never reported SERVING; log:\n" + Log();
  return false;
}

GallopdProcess::~GallopdProcess() {
  if (pid_ > 0 && !stopped_) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

int GallopdProcess::Stop(int timeout_seconds) {
  if (pid_ <= 0 || stopped_) return -1;
  channel_.reset();
  kill(pid_, SIGTERM);
  const auto deadline = SecondsFromNow(timeout_seconds);
  int status = 0;
  while (true) {
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) break;
    if (std::chrono::system_clock::now() > deadline) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
      stopped_ = true;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stopped_ = true;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::shared_ptr<grpc::Channel> GallopdProcess::NewChannel() const { return NewChannel(identity_); }

std::shared_ptr<grpc::Channel> GallopdProcess::NewChannel(const ClientIdentity& identity) const {
  grpc::ChannelArguments args;
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!tls_root_pem_.empty()) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = tls_root_pem_;
    ssl.pem_cert_chain = identity.tls_cert_pem;
    ssl.pem_private_key = identity.tls_key_pem;
    credentials = grpc::SslCredentials(ssl);
    args.SetSslTargetNameOverride("localhost");
  }
  return client::CreateChannelWithToken(address_, credentials, args, identity.bearer_token);
}

std::unique_ptr<v1::Motion::Stub> GallopdProcess::NewStub() const {
  return v1::Motion::NewStub(NewChannel());
}

std::unique_ptr<v1::Motion::Stub> GallopdProcess::NewStub(const ClientIdentity& identity) const {
  return v1::Motion::NewStub(NewChannel(identity));
}

int GallopdProcess::Health() const { return Health(identity_); }

int GallopdProcess::Health(const ClientIdentity& identity) const {
  auto stub = grpc::health::v1::Health::NewStub(NewChannel(identity));
  grpc::ClientContext context;
  context.set_deadline(SecondsFromNow(2));
  grpc::health::v1::HealthCheckRequest request;
  grpc::health::v1::HealthCheckResponse response;
  if (!stub->Check(&context, request, &response).ok()) return -1;
  return static_cast<int>(response.status());
}

int GallopdProcess::ServiceHealth(const std::string& service) const {
  auto stub = grpc::health::v1::Health::NewStub(NewChannel());
  grpc::ClientContext context;
  context.set_deadline(SecondsFromNow(2));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  if (!stub->Check(&context, request, &response).ok()) return -1;
  return static_cast<int>(response.status());
}

std::vector<std::string> GallopdProcess::ReflectedServices() const {
  auto stub = grpc::reflection::v1alpha::ServerReflection::NewStub(NewChannel());
  grpc::ClientContext context;
  context.set_deadline(SecondsFromNow(5));
  auto stream = stub->ServerReflectionInfo(&context);
  grpc::reflection::v1alpha::ServerReflectionRequest request;
  request.set_list_services("");
  std::vector<std::string> names;
  if (!stream->Write(request)) return names;
  stream->WritesDone();
  grpc::reflection::v1alpha::ServerReflectionResponse response;
  while (stream->Read(&response)) {
    for (const auto& s : response.list_services_response().service()) names.push_back(s.name());
  }
  if (!stream->Finish().ok()) names.clear();
  return names;
}

google::rpc::ErrorInfo ErrorInfoOf(const grpc::Status& status) {
  google::rpc::ErrorInfo info;
  google::rpc::Status details;
  if (!details.ParseFromString(status.error_details())) return info;
  for (const google::protobuf::Any& detail : details.details()) {
    if (detail.UnpackTo(&info)) return info;
  }
  return info;
}

std::vector<std::string> BadRequestFieldsOf(const grpc::Status& status) {
  std::vector<std::string> fields;
  google::rpc::Status details;
  google::rpc::BadRequest bad_request;
  if (!details.ParseFromString(status.error_details())) return fields;
  for (const google::protobuf::Any& detail : details.details()) {
    if (!detail.UnpackTo(&bad_request)) continue;
    for (const auto& violation : bad_request.field_violations()) {
      fields.push_back(violation.field());
    }
  }
  return fields;
}

bool GallopdProcess::ReflectionDescribes(const std::string& symbol) const {
  auto stub = grpc::reflection::v1alpha::ServerReflection::NewStub(NewChannel());
  grpc::ClientContext context;
  context.set_deadline(SecondsFromNow(5));
  auto stream = stub->ServerReflectionInfo(&context);
  grpc::reflection::v1alpha::ServerReflectionRequest request;
  request.set_file_containing_symbol(symbol);
  if (!stream->Write(request)) return false;
  stream->WritesDone();
  bool described = false;
  grpc::reflection::v1alpha::ServerReflectionResponse response;
  while (stream->Read(&response)) {
    described = described || response.file_descriptor_response().file_descriptor_proto_size() > 0;
  }
  return stream->Finish().ok() && described;
}

int64_t GallopdProcess::PeakRssKb() const {
  std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

double GallopdProcess::CpuMs() const {
  std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
  const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Fields after the parenthesised command name, which may itself hold spaces.
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14 || i == 15) ticks += std::stod(field);  // utime, stime
  }
  return 1000 * ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::string GallopdProcess::Log() const {
  std::ifstream in(log_path_);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool MakeTestCa(const std::filesystem::path& dir, const std::string& name, TestCertificate* ca,
                std::string* error) {
  return RunOpenssl(dir,
                    {"req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                     "-nodes", "-keyout", name + ".key", "-out", name + ".pem", "-days", "2",
                     "-subj", "/CN=" + name},
                    error) &&
         ReadCertificate(dir, name, ca, error);
}

bool IssueTestCertificate(const TestCertificate& ca, const std::filesystem::path& dir,
                          const std::string& common_name, TestCertificate* certificate,
                          std::string* error) {
  const std::string extensions = common_name + ".ext";
  std::ofstream(dir / extensions)
      << "basicConstraints=CA:FALSE\nsubjectAltName=DNS:localhost,IP:127.0.0.1\n";
  return RunOpenssl(dir,
                    {"req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                     "-nodes", "-keyout", common_name + ".key", "-out", common_name + ".csr",
                     "-subj", "/CN=" + common_name},
                    error) &&
         RunOpenssl(dir,
                    {"x509", "-req", "-in", common_name + ".csr", "-CA", ca.cert_path.string(),
                     "-CAkey", ca.key_path.string(), "-CAcreateserial", "-days", "2", "-out",
                     common_name + ".pem", "-extfile", extensions},
                    error) &&
         ReadCertificate(dir, common_name, certificate, error);
}

std::string ReadFileOrEmpty(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::map<std::string, int64_t> CountRowsReadOnly(const std::filesystem::path& db) {
  std::map<std::string, int64_t> rows;
  sqlite3* handle = nullptr;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(handle);
    return rows;
  }
  sqlite3_busy_timeout(handle, 5000);
  std::vector<std::string> tables;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(handle,
                         "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE "
                         "'sqlite_%' ORDER BY name",
                         -1, &s, nullptr) == SQLITE_OK) {
    while (sqlite3_step(s) == SQLITE_ROW) {
      tables.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)));
    }
  }
  sqlite3_finalize(s);
  for (const std::string& table : tables) {
    const std::string sql = "SELECT count(*) FROM \"" + table + "\"";
    if (sqlite3_prepare_v2(handle, sql.c_str(), -1, &s, nullptr) == SQLITE_OK &&
        sqlite3_step(s) == SQLITE_ROW) {
      rows[table] = sqlite3_column_int64(s, 0);
    }
    sqlite3_finalize(s);
  }
  sqlite3_close(handle);
  return rows;
}

std::vector<SyntheticUpload> EncodeSyntheticLibrary(const synthetic::LibraryOptions& options) {
  std::vector<SyntheticUpload> uploads;
  for (const synthetic::SyntheticAnimation& a : synthetic::GenerateSyntheticLibrary(options)) {
    SyntheticUpload u;
    u.name = a.name;
    u.body = a.body;
    u.motion = std::string(synthetic::MotionName(a.motion));
    u.num_vertices = a.mesh.num_vertices();
    u.num_triangles = a.mesh.num_triangles();
    absl::StatusOr<std::vector<std::string>> frames = EncodeDracoFrames(a.mesh);
    if (!frames.ok()) continue;  // the test that uses it sees the entry missing
    u.frames = *std::move(frames);
    uploads.push_back(std::move(u));
  }
  return uploads;
}

const std::vector<SyntheticUpload>& SmallLibrary() {
  static const std::vector<SyntheticUpload>* library = [] {
    synthetic::LibraryOptions options;
    options.frames = 16;
    options.bodies = {"pony", "greyhound", "giraffe"};
    options.motions = {synthetic::Motion::kWalk, synthetic::Motion::kGallop,
                       synthetic::Motion::kJump, synthetic::Motion::kHeadNod};
    return new std::vector<SyntheticUpload>(EncodeSyntheticLibrary(options));
  }();
  return *library;
}

grpc::Status IngestMessages(v1::Motion::Stub& stub, const std::vector<v1::IngestRequest>& messages,
                            v1::IngestResponse* response) {
  grpc::ClientContext context;
  auto writer = stub.Ingest(&context, response);
  for (const v1::IngestRequest& m : messages) {
    if (!writer->Write(m)) break;  // the server already answered; Finish() says why
  }
  writer->WritesDone();
  return writer->Finish();
}

grpc::Status IngestFrames(v1::Motion::Stub& stub, const std::string& name,
                          const std::vector<std::string>& tags,
                          const std::vector<std::string>& frames, v1::IngestResponse* response) {
  std::vector<v1::IngestRequest> messages(1 + frames.size());
  v1::AnimationHeader* header = messages[0].mutable_header();
  header->set_name(name);
  for (const std::string& t : tags) header->add_tags(t);
  header->set_frame_rate(24);
  for (size_t p = 0; p < frames.size(); ++p) messages[p + 1].set_frame(frames[p]);
  return IngestMessages(stub, messages, response);
}

grpc::Status QueryMessages(v1::Motion::Stub& stub, const std::vector<v1::QueryRequest>& messages,
                           v1::QueryResponse* response) {
  grpc::ClientContext context;
  context.set_deadline(SecondsFromNow(300));
  auto writer = stub.Query(&context, response);
  for (const v1::QueryRequest& m : messages) {
    if (!writer->Write(m)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

grpc::Status QueryById(v1::Motion::Stub& stub, int64_t id, int top_k, v1::QueryResponse* response,
                       v1::Aligner aligner) {
  std::vector<v1::QueryRequest> messages(1);
  v1::QueryHeader* header = messages[0].mutable_header();
  header->set_animation_id(id);
  header->set_top_k(top_k);
  header->set_aligner(aligner);
  return QueryMessages(stub, messages, response);
}

grpc::Status QueryUpload(v1::Motion::Stub& stub, const std::vector<std::string>& frames, int top_k,
                         v1::QueryResponse* response) {
  std::vector<v1::QueryRequest> messages(1 + frames.size());
  v1::QueryHeader* header = messages[0].mutable_header();
  header->mutable_upload()->set_frame_rate(24);
  header->set_top_k(top_k);
  for (size_t p = 0; p < frames.size(); ++p) messages[p + 1].set_frame(frames[p]);
  return QueryMessages(stub, messages, response);
}

int GallopdProcess::Kill() {
  if (pid_ <= 0 || stopped_) return -1;
  channel_.reset();
  kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  stopped_ = true;
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
}

GallopdProcess::Resources GallopdProcess::SampleResources() const {
  Resources r;
  const std::string proc = "/proc/" + std::to_string(pid_);
  std::ifstream status(proc + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) r.rss_kb = std::stoll(line.substr(6));
    if (line.rfind("Threads:", 0) == 0) r.threads = std::stoi(line.substr(8));
  }
  std::error_code error;
  std::filesystem::directory_iterator fds(proc + "/fd", error);
  if (!error) {
    r.open_fds = static_cast<int>(std::distance(fds, std::filesystem::directory_iterator()));
  }
  return r;
}

absl::StatusOr<std::vector<std::string>> QueryColumnReadOnly(const std::filesystem::path& db,
                                                             const std::string& sql) {
  sqlite3* handle = nullptr;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string message = sqlite3_errmsg(handle);
    sqlite3_close(handle);
    return absl::UnavailableError(absl::StrCat("sqlite3_open_v2(", db.string(), "): ", message));
  }
  sqlite3_busy_timeout(handle, 5000);
  std::vector<std::string> column;
  sqlite3_stmt* s = nullptr;
  int rc = sqlite3_prepare_v2(handle, sql.c_str(), -1, &s, nullptr);
  while (rc == SQLITE_OK && (rc = sqlite3_step(s)) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(s, 0);
    column.emplace_back(text == nullptr ? "" : reinterpret_cast<const char*>(text));
    rc = SQLITE_OK;
  }
  const std::string message = sqlite3_errmsg(handle);
  sqlite3_finalize(s);
  sqlite3_close(handle);
  if (rc != SQLITE_DONE) return absl::InternalError(absl::StrCat("'", sql, "': ", message));
  return column;
}

grpc::Status TrainModelToEnd(v1::Motion::Stub& stub, const v1::TrainModelRequest& request) {
  grpc::Status status;
  for (int attempt = 0; attempt < 100; ++attempt) {
    grpc::ClientContext context;
    auto reader = stub.TrainModel(&context, request);
    v1::TrainModelProgress progress;
    while (reader->Read(&progress)) {
    }
    status = reader->Finish();
    if (status.error_code() != grpc::ABORTED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return status;
}

}  // namespace gallop::testing
