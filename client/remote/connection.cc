#include "client/remote/connection.h"

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/client_interceptor.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace gallop::client {
namespace {

// Adds the authorization header to every call of the channel it was made for.
class BearerTokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit BearerTokenInterceptor(std::string header) : header_(std::move(header)) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->emplace("authorization", header_);
    }
    methods->Proceed();
  }

 private:
  const std::string header_;
};

class BearerTokenInterceptorFactory final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerTokenInterceptorFactory(const std::string& token) : header_("Bearer " + token) {}

  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo* /*info*/) override {
    return new BearerTokenInterceptor(header_);
  }

 private:
  const std::string header_;
};

// The content of the file `path` given to `flag`; NOT_FOUND naming both when it cannot be read.
absl::StatusOr<std::string> ReadFlagFile(absl::string_view flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(flag, " ", path, ": cannot open"));
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(
    const RemoteFlags& flags) {
  if (flags.tls_client_cert.empty() != flags.tls_client_key.empty()) {
    return absl::InvalidArgumentError(
        "--tls-client-cert and --tls-client-key must be given together");
  }
  if (!flags.tls && flags.tls_ca.empty() && flags.tls_client_cert.empty()) {
    return grpc::InsecureChannelCredentials();
  }
  grpc::SslCredentialsOptions ssl;  // empty roots: the system's
  if (!flags.tls_ca.empty()) {
    absl::StatusOr<std::string> roots = ReadFlagFile("--tls-ca", flags.tls_ca);
    if (!roots.ok()) return roots.status();
    ssl.pem_root_certs = *roots;
  }
  if (!flags.tls_client_cert.empty()) {
    absl::StatusOr<std::string> cert = ReadFlagFile("--tls-client-cert", flags.tls_client_cert);
    if (!cert.ok()) return cert.status();
    absl::StatusOr<std::string> key = ReadFlagFile("--tls-client-key", flags.tls_client_key);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *cert;
    ssl.pem_private_key = *key;
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

void AddRemoteFlags(CLI::App* cmd, RemoteFlags& flags) {
  cmd->add_option("--server", flags.server,
                  absl::StrCat("gallopd address host:port (default: $", kServerEnvVar, ", else ",
                               kDefaultServer, ")"))
      ->type_name("ADDR");
  cmd->add_flag("--tls", flags.tls, "Connect with TLS, trusting the system's root certificates");
  cmd->add_option("--tls-ca", flags.tls_ca,
                  "Connect with TLS, trusting the root certificates in this PEM file")
      ->type_name("FILE");
  cmd->add_option(
         "--tls-client-cert", flags.tls_client_cert,
         "Connect with TLS, presenting this PEM client certificate (with --tls-client-key)")
      ->type_name("FILE");
  cmd->add_option("--tls-client-key", flags.tls_client_key, "PEM private key of --tls-client-cert")
      ->type_name("FILE");
  cmd->add_option("--token-file", flags.token_file,
                  absl::StrCat("File holding the bearer token sent with every call (default: $",
                               kTokenEnvVar, ", else none)"))
      ->type_name("FILE");
  cmd->add_option("--timeout", flags.timeout_seconds,
                  "Deadline of each call to the server in seconds (0: the command's default)")
      ->check(CLI::NonNegativeNumber)
      ->type_name("SECONDS");
}

std::string ServerAddress(const RemoteFlags& flags) {
  if (!flags.server.empty()) return flags.server;
  if (const char* env = std::getenv(kServerEnvVar); env != nullptr && env[0] != '\0') return env;
  return kDefaultServer;
}

absl::StatusOr<std::string> BearerToken(const RemoteFlags& flags) {
  std::string source;
  std::string token;
  if (!flags.token_file.empty()) {
    absl::StatusOr<std::string> content = ReadFlagFile("--token-file", flags.token_file);
    if (!content.ok()) return content.status();
    source = absl::StrCat("--token-file ", flags.token_file);
    token = std::string(absl::StripAsciiWhitespace(*content));
    if (token.empty()) return absl::InvalidArgumentError(absl::StrCat(source, " is empty"));
  } else if (const char* env = std::getenv(kTokenEnvVar); env != nullptr) {
    source = absl::StrCat("$", kTokenEnvVar);
    token = std::string(absl::StripAsciiWhitespace(env));
  }
  for (char c : token) {
    if (c <= ' ' || c >= 0x7f) {
      return absl::InvalidArgumentError(absl::StrCat(
          source, " holds a space or a character outside printable ASCII; a token has none"));
    }
  }
  return token;
}

std::shared_ptr<grpc::Channel> CreateChannelWithToken(
    const std::string& address, const std::shared_ptr<grpc::ChannelCredentials>& credentials,
    const grpc::ChannelArguments& arguments, const std::string& token) {
  if (token.empty()) return grpc::CreateCustomChannel(address, credentials, arguments);
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> factories;
  factories.push_back(std::make_unique<BearerTokenInterceptorFactory>(token));
  return grpc::experimental::CreateCustomChannelWithInterceptors(address, credentials, arguments,
                                                                 std::move(factories));
}

absl::StatusOr<std::shared_ptr<grpc::Channel>> OpenChannel(const RemoteFlags& flags) {
  absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials = ChannelCredentials(flags);
  if (!credentials.ok()) return credentials.status();
  absl::StatusOr<std::string> token = BearerToken(flags);
  if (!token.ok()) return token.status();
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(-1);
  return CreateChannelWithToken(ServerAddress(flags), *credentials, arguments, *token);
}

void SetDeadline(grpc::ClientContext& context, const RemoteFlags& flags, double default_seconds) {
  const double seconds = flags.timeout_seconds > 0 ? flags.timeout_seconds : default_seconds;
  if (seconds <= 0) return;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
}

absl::Status FromGrpcStatus(const grpc::Status& status, const RemoteFlags& flags,
                            absl::string_view what) {
  const auto code = static_cast<absl::StatusCode>(status.error_code());
  const std::string address = ServerAddress(flags);
  const std::string name = absl::StatusCodeToString(code);
  std::string message;
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
      message = absl::StrCat(what, ": gallopd at ", address, " is unavailable (", name, ": ",
                             status.error_message(), "); check that it runs there (--server or $",
                             kServerEnvVar, ") and retry");
      break;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      message = absl::StrCat(what, ": gallopd at ", address,
                             " did not answer in time (DEADLINE_EXCEEDED); raise --timeout");
      break;
    case grpc::StatusCode::FAILED_PRECONDITION:
      message = absl::StrCat(what, ": ", status.error_message(), " (", name, ")");
      break;
    case grpc::StatusCode::UNAUTHENTICATED:
      message = absl::StrCat(what, ": ", status.error_message(), " (", name,
                             "; give the token with --token-file or $", kTokenEnvVar,
                             ", and check --tls/--tls-ca/--tls-client-cert)");
      break;
    case grpc::StatusCode::PERMISSION_DENIED:
      message = absl::StrCat(what, ": ", status.error_message(), " (", name,
                             "; the server's token file sets each caller's role)");
      break;
    default:
      message = absl::StrCat(what, ": ", status.error_message(), " (", name, ")");
      break;
  }
  return absl::Status(code, message);
}

}  // namespace gallop::client
