// `gallop health`: asks gallopd's standard health service (grpc.health.v1.Health/Check)
// whether it is serving; exits 0 when it is. Used as the container health check
// (deploy/docker-compose.yml) and by deploy/demo.sh to wait for the server.
#ifndef GALLOP_CLIENT_REMOTE_HEALTH_COMMAND_H_
#define GALLOP_CLIENT_REMOTE_HEALTH_COMMAND_H_

#include <CLI/App.hpp>
#include <ostream>
#include <string>

#include "absl/status/status.h"
#include "client/remote/connection.h"

namespace gallop::client {

struct HealthFlags {
  RemoteFlags remote;
  // "" asks about the server as a whole; "gallop.v1.Motion" about the service.
  std::string service;
  // Do not print "SERVING".
  bool quiet = false;
};

// Registers the subcommand on `app`, bound to `flags` (which must outlive parsing).
CLI::App* AddHealthCommand(CLI::App& app, HealthFlags& flags);

// Prints the serving status ("SERVING") to `out` and returns OK when it is SERVING; otherwise
// UNAVAILABLE naming the status (NOT_SERVING while shutting down) or the call's error. Default
// deadline 5 seconds.
absl::Status RunHealth(const HealthFlags& flags, std::ostream& out);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_HEALTH_COMMAND_H_
