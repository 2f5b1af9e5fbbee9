#include "client/remote/health_command.h"

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
// SerializationTraits for protobuf messages, which the generic stub needs.
#include <grpcpp/impl/codegen/proto_utils.h>

#include <CLI/CLI.hpp>
#include <future>

#include "absl/strings/str_cat.h"
#include "client/remote/health_check.pb.h"

namespace gallop::client {
namespace {

constexpr char kCheckMethod[] = "/grpc.health.v1.Health/Check";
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
  grpc::TemplatedGenericStub<health::HealthCheckRequest, health::HealthCheckResponse> stub(
      *channel);
  grpc::ClientContext context;
  SetDeadline(context, flags.remote, kHealthDeadlineSeconds);
  health::HealthCheckRequest request;
  request.set_service(flags.service);
  health::HealthCheckResponse response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, kCheckMethod, grpc::StubOptions(), &request, &response,
                 [&done](grpc::Status status) { done.set_value(std::move(status)); });
  const grpc::Status status = done.get_future().get();
  const std::string what =
      flags.service.empty() ? std::string("health") : absl::StrCat("health ", flags.service);
  if (!status.ok()) return FromGrpcStatus(status, flags.remote, what);
  const std::string name = health::HealthCheckResponse::ServingStatus_Name(response.status());
  if (response.status() != health::HealthCheckResponse::SERVING) {
    return absl::UnavailableError(
        absl::StrCat(what, ": gallopd at ", ServerAddress(flags.remote), " reports ", name));
  }
  if (!flags.quiet) out << name << "\n" << std::flush;
  return absl::OkStatus();
}

}  // namespace gallop::client
