// Helpers over absl::Status shared by every layer.
#ifndef GALLOP_CORE_STATUS_UTIL_H_
#define GALLOP_CORE_STATUS_UTIL_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace gallop {

// `status` with "<context>: " put in front of its message and its code kept; OK stays OK.
// Annotate(NotFoundError("no such file"), "model.bin") is NOT_FOUND "model.bin: no such file".
absl::Status Annotate(const absl::Status& status, absl::string_view context);

}  // namespace gallop

#endif  // GALLOP_CORE_STATUS_UTIL_H_
