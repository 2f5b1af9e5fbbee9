// Internal to storage/: creates a database file and its folders private to the server's user
// before SQLite opens it. SQLite itself would create the file with mode 0644 less the umask,
// readable by every local user; it gives the -wal and -shm files it creates later the mode of
// the database file, so creating that file private keeps all three private.
#ifndef GALLOP_STORAGE_DATABASE_FILE_H_
#define GALLOP_STORAGE_DATABASE_FILE_H_

#include <string>

#include "absl/status/status.h"

namespace gallop::storage::internal {

// Mode of a database file this process creates, whatever the umask.
inline constexpr unsigned kDatabaseFileMode = 0600;
// Mode of each folder it creates on the way to the file, whatever the umask.
inline constexpr unsigned kDatabaseFolderMode = 0700;

// Creates the missing folders of `path` with kDatabaseFolderMode and, when `path` does not
// exist, an empty file with kDatabaseFileMode (SQLite takes an empty file for a new database).
// Existing folders and files keep their modes. FAILED_PRECONDITION naming the folder or file
// and the system's reason when one cannot be created.
absl::Status CreatePrivateDatabaseFile(const std::string& path);

}  // namespace gallop::storage::internal

#endif  // GALLOP_STORAGE_DATABASE_FILE_H_
