// GALLOP_RETURN_IF_ERROR and GALLOP_ASSIGN_OR_RETURN for absl::Status / absl::StatusOr code paths.
#ifndef GALLOP_CORE_STATUS_MACROS_H_
#define GALLOP_CORE_STATUS_MACROS_H_

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define GALLOP_CONCAT_INNER_(a, b) a##b
#define GALLOP_CONCAT_(a, b) GALLOP_CONCAT_INNER_(a, b)

#define GALLOP_RETURN_IF_ERROR(expr)                 \
  do {                                               \
    const ::absl::Status gallop_status_ = (expr);    \
    if (!gallop_status_.ok()) return gallop_status_; \
  } while (false)

#define GALLOP_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                  \
  if (!tmp.ok()) return std::move(tmp).status();      \
  lhs = std::move(tmp).value()

// GALLOP_ASSIGN_OR_RETURN(auto mesh, ReadMesh(path));
#define GALLOP_ASSIGN_OR_RETURN(lhs, expr) \
  GALLOP_ASSIGN_OR_RETURN_IMPL_(GALLOP_CONCAT_(gallop_statusor_, __LINE__), lhs, expr)

#endif  // GALLOP_CORE_STATUS_MACROS_H_
