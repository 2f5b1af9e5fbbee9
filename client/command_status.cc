#include "client/command_status.h"

#include <utility>

#include "absl/strings/cord.h"

namespace gallop::client {
namespace {

constexpr char kUsagePayload[] = "gallop.dev/usage-error";

}  // namespace

absl::Status UsageError(absl::string_view message) {
  return AsUsageError(absl::InvalidArgumentError(message));
}

absl::Status AsUsageError(absl::Status status) {
  if (!status.ok()) status.SetPayload(kUsagePayload, absl::Cord("1"));
  return status;
}

int ExitCodeFor(const absl::Status& status) {
  if (status.ok()) return kExitOk;
  return status.GetPayload(kUsagePayload).has_value() ? kExitUsageError : kExitInputError;
}

}  // namespace gallop::client
