// How a `gallop` command reports failure: an absl::Status whose message is printed, and an exit
// code derived from it. Usage errors (a flag value the input cannot accept, detected after
// parsing) carry a payload so that they exit with 2 like parse errors; every other error (input
// missing or corrupt, output not writable) exits with 1.
#ifndef GALLOP_CLIENT_COMMAND_STATUS_H_
#define GALLOP_CLIENT_COMMAND_STATUS_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace gallop::client {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInputError = 1;
inline constexpr int kExitUsageError = 2;

// INVALID_ARGUMENT with `message`, marked as a usage error.
absl::Status UsageError(absl::string_view message);
// `status` (not OK) marked as a usage error, code and message unchanged.
absl::Status AsUsageError(absl::Status status);

// kExitOk for OK, kExitUsageError for a marked status, kExitInputError otherwise.
int ExitCodeFor(const absl::Status& status);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_COMMAND_STATUS_H_
