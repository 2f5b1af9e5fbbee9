// Helpers over absl::Status shared by every layer, and the machine-readable details a status
// carries to a client: a reason (an UPPER_SNAKE_CASE identifier a program can switch on, e.g.
// MODEL_NOT_TRAINED), key-value metadata of that reason (e.g. flag = --max-frames), and the
// request fields at fault. They travel as payloads of the absl::Status; the gRPC edge turns them
// into google.rpc.ErrorInfo and google.rpc.BadRequest (docs/api.md#error-details).
#ifndef GALLOP_CORE_STATUS_UTIL_H_
#define GALLOP_CORE_STATUS_UTIL_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace gallop {

// `status` with "<context>: " put in front of its message; its code and details are kept, OK
// stays OK. Annotate(NotFoundError("no such file"), "model.bin") is NOT_FOUND "model.bin: no such
// file".
absl::Status Annotate(const absl::Status& status, absl::string_view context);

// `status` (not OK) with the reason `reason`, replacing any earlier one. OK stays OK.
absl::Status WithReason(absl::Status status, absl::string_view reason);
// `status` (not OK) with one more metadata entry `key` = `value` of its reason.
absl::Status WithReasonMetadata(absl::Status status, absl::string_view key,
                                absl::string_view value);
// `status` (not OK) naming `field` (a request field path, e.g. "top_k") as at fault; the
// description is the status message.
absl::Status WithField(absl::Status status, absl::string_view field);

// `status` (not OK) with the reason LIMIT_EXCEEDED and metadata flag = `flag` (the option that
// sets the limit, e.g. "--max-frames") and limit = `limit`.
absl::Status WithLimit(absl::Status status, absl::string_view flag, int64_t limit);

// The details `status` carries; empty / nullopt when none.
std::optional<std::string> StatusReason(const absl::Status& status);
std::vector<std::pair<std::string, std::string>> StatusReasonMetadata(const absl::Status& status);
std::vector<std::string> StatusFields(const absl::Status& status);

}  // namespace gallop

#endif  // GALLOP_CORE_STATUS_UTIL_H_
