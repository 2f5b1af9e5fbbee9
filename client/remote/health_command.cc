#include "client/remote/health_command.h"

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>

#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace gallop::client {
namespace {

using ::grpc::health::v1::Health;
using ::grpc::health::v1::HealthCheckRequest;
using ::grpc::health::v1::HealthCheckResponse;

// A health check that takes longer than this is as good as a failed one.
constexpr double kHealthDeadlineSeconds = 5;

}  // namespace

CLI::App* AddHealthCommand(CLI::App& app, HealthFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "health", "Ask gallopd's health service whether it serves (exit 0 when SERVING)");
  cmd->add_option("--service", flags.service,
                  "Service to ask about (default: the server as a whole)")
      ->type_name("NAME");
  cmd->add_flag("-q,--quiet", flags.quiet, "Print nothing; only the exit status tells");
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

absl::Status RunHealth(const HealthFlags& flags, std::ostream& out) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = OpenChannel(flags.remote);
  if (!channel.ok()) return channel.status();
  std::unique_ptr<Health::Stub> stub = Health::NewStub(*channel);
  grpc::ClientContext context;
  SetDeadline(context, flags.remote, kHealthDeadlineSeconds);
  HealthCheckRequest request;
  request.set_service(flags.service);
  HealthCheckResponse response;
  const grpc::Status status = stub->Check(&context, request, &response);
  const std::string what =
      flags.service.empty() ? std::string("health") : absl::StrCat("health ", flags.service);
  if (!status.ok()) return FromGrpcStatus(status, flags.remote, what);
  const std::string name = HealthCheckResponse::ServingStatus_Name(response.status());
  if (response.status() != HealthCheckResponse::SERVING) {
    return absl::UnavailableError(
        absl::StrCat(what, ": gallopd at ", ServerAddress(flags.remote), " reports ", name));
  }
  if (!flags.quiet) out << name << "\n" << std::flush;
  return absl::OkStatus();
}

}  // namespace gallop::client
