#include "storage/database_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace gallop::storage::internal {
namespace {

absl::Status CannotCreate(absl::string_view what, const std::filesystem::path& path, int error) {
  return absl::FailedPreconditionError(
      absl::StrCat("cannot create ", what, " '", path.string(),
                   "': ", std::error_code(error, std::generic_category()).message()));
}

// mkdir -p with kDatabaseFolderMode for the folders it makes.
absl::Status CreateMissingFolders(const std::filesystem::path& folder) {
  std::error_code ec;
  if (folder.empty() || std::filesystem::is_directory(folder, ec)) return absl::OkStatus();
  GALLOP_RETURN_IF_ERROR(CreateMissingFolders(folder.parent_path()));
  if (mkdir(folder.c_str(), kDatabaseFolderMode) != 0) {
    // EEXIST: another process made it meanwhile, or it is a file; opening the database in it
    // then reports what is wrong.
    if (errno == EEXIST) return absl::OkStatus();
    return CannotCreate("directory", folder, errno);
  }
  // mkdir applies the umask; chmod does not.
  if (chmod(folder.c_str(), kDatabaseFolderMode) != 0) {
    return CannotCreate("directory", folder, errno);
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CreatePrivateDatabaseFile(const std::string& path) {
  const std::filesystem::path file(path);
  GALLOP_RETURN_IF_ERROR(CreateMissingFolders(file.parent_path()));
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, kDatabaseFileMode);
  if (fd < 0) {
    if (errno == EEXIST) return absl::OkStatus();
    return CannotCreate("database file", file, errno);
  }
  // open applies the umask; fchmod does not.
  const int chmod_result = fchmod(fd, kDatabaseFileMode);
  const int chmod_errno = errno;
  close(fd);
  if (chmod_result != 0) return CannotCreate("database file", file, chmod_errno);
  return absl::OkStatus();
}

}  // namespace gallop::storage::internal
