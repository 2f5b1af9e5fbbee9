#include "client/remote/connection.h"

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace gallop::client {

void AddRemoteFlags(CLI::App* cmd, RemoteFlags& flags) {
  cmd->add_option("--server", flags.server,
                  absl::StrCat("gallopd address host:port (default: $", kServerEnvVar, ", else ",
                               kDefaultServer, ")"))
      ->type_name("ADDR");
  cmd->add_flag("--tls", flags.tls, "Connect with TLS, trusting the system's root certificates");
  cmd->add_option("--tls-ca", flags.tls_ca,
                  "Connect with TLS, trusting the root certificates in this PEM file")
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

absl::StatusOr<std::shared_ptr<grpc::Channel>> OpenChannel(const RemoteFlags& flags) {
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (!flags.tls_ca.empty()) {
    std::ifstream in(flags.tls_ca, std::ios::binary);
    if (!in) return absl::NotFoundError(absl::StrCat("--tls-ca ", flags.tls_ca, ": cannot open"));
    std::ostringstream pem;
    pem << in.rdbuf();
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = pem.str();
    credentials = grpc::SslCredentials(ssl);
  } else if (flags.tls) {
    credentials = grpc::SslCredentials(grpc::SslCredentialsOptions());
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(-1);
  return grpc::CreateCustomChannel(ServerAddress(flags), credentials, arguments);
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
      message =
          absl::StrCat(what, ": ", status.error_message(), " (", name, "; check --tls/--tls-ca)");
      break;
    default:
      message = absl::StrCat(what, ": ", status.error_message(), " (", name, ")");
      break;
  }
  return absl::Status(code, message);
}

}  // namespace gallop::client
