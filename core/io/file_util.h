// File helpers of the core/io readers and writers, public for every layer that reads or writes
// animation files: whole-file reads and writes with statuses that name the path, and listing a
// folder's frame files in frame-number order.
#ifndef GALLOP_CORE_IO_FILE_UTIL_H_
#define GALLOP_CORE_IO_FILE_UTIL_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace gallop {

// The whole content of `file`. NOT_FOUND when it does not exist, INVALID_ARGUMENT when it is a
// directory, the errno-derived code for other failures; messages name the file.
absl::StatusOr<std::string> ReadFileToString(const std::filesystem::path& file);

// Replaces `file` with `data`. Errors carry the errno-derived code and name the file.
absl::Status WriteStringToFile(const std::filesystem::path& file, absl::string_view data);

// The value of the last run of decimal digits in `name` (e.g. "walk2_frame10" -> 10); nullopt
// when there is none or it does not fit in 63 bits.
std::optional<int64_t> LastNumberIn(absl::string_view name);

// True when `file`'s extension equals `extension` (".obj"), ignoring ASCII case.
bool HasExtension(const std::filesystem::path& file, absl::string_view extension);

// The regular files in `dir` whose extension is `extension` (case-insensitive, e.g. ".drc"),
// ordered by the last number in their stem, so frame_2 comes before frame_10.
// Errors: NOT_FOUND when `dir` does not exist; INVALID_ARGUMENT when it is not a directory,
// holds no such file, a file's stem has no number, or two files carry the same number.
absl::StatusOr<std::vector<std::filesystem::path>> ListFramesByNumber(
    const std::filesystem::path& dir, absl::string_view extension);

// The two files of an OBJ + point-cache pair (NAME.obj and NAME<cache_extension>, e.g. ".pc2")
// named by either one; INVALID_ARGUMENT for a path with another extension.
struct ObjCachePaths {
  std::filesystem::path obj;
  std::filesystem::path cache;
};
absl::StatusOr<ObjCachePaths> ObjAndCachePaths(const std::filesystem::path& obj_or_cache,
                                               absl::string_view cache_extension);

// OK when `dir` exists as a directory or can be created, and holds no file with `extension`
// (a later read of the folder would mix stale frames into the new animation:
// FAILED_PRECONDITION naming one such file).
absl::Status PrepareEmptyFrameFolder(const std::filesystem::path& dir, absl::string_view extension);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_FILE_UTIL_H_
