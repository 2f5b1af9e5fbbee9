// The store against its files and the volume under them: modes of the files it creates, a
// database that cannot grow (PRAGMA max_page_count, and a real EFBIG from the file size limit),
// and the checkpoint at Close().
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "storage/sqlite_store.h"
#include "tests/test_support.h"

namespace gallop::storage {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

// A valid animation of four frames of about `frame_bytes` each, one triangle and one key frame:
// the least analysis that passes validation, so the frames are what fills the database.
NewAnimation BulkyAnimation(int seed, size_t frame_bytes) {
  NewAnimation a;
  a.name = absl::StrCat("bulky ", seed);
  a.frame_rate = 24;
  a.num_vertices = 3;
  a.num_triangles = 1;
  for (int p = 0; p < 4; ++p) {
    a.frames.push_back(absl::StrCat(std::string(frame_bytes, static_cast<char>('a' + p)), seed));
  }
  a.analysis.temporal.boundaries = {0};
  a.analysis.temporal.segment_ds = {0};
  const Graph one_rigid_node{{NodeKind::kRigid}, {1}, {}};
  a.evolving_graph.key_frames = {KeyFrame{0, 3, {}, one_rigid_node, {}}};
  return a;
}

unsigned ModeOf(const std::filesystem::path& path) {
  struct stat s {};
  EXPECT_EQ(stat(path.c_str(), &s), 0) << path;
  return s.st_mode & 0777;
}

// Inserts BulkyAnimation(first, ...), (first + 1, ...), ... until one fails or `count` are in;
// returns how many went in and the first error.
std::pair<int, absl::Status> InsertBulky(SqliteStore& store, int first, int count,
                                         size_t frame_bytes) {
  for (int i = 0; i < count; ++i) {
    absl::StatusOr<InsertedAnimation> inserted =
        store.InsertAnimation(BulkyAnimation(first + i, frame_bytes));
    if (!inserted.ok()) return {i, inserted.status()};
  }
  return {count, absl::OkStatus()};
}

// Sets the process's umask for the scope.
class ScopedUmask {
 public:
  explicit ScopedUmask(mode_t mask) : previous_(umask(mask)) {}
  ~ScopedUmask() { umask(previous_); }

 private:
  mode_t previous_;
};

// Lowers this process's soft file size limit for the scope, with SIGXFSZ ignored so a write
// past it fails with EFBIG (as in gallopd) instead of killing the test.
class ScopedFileSizeLimit {
 public:
  explicit ScopedFileSizeLimit(rlim_t bytes) {
    previous_handler_ = signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &previous_);
    rlimit lowered = previous_;
    lowered.rlim_cur = bytes;
    ok_ = setrlimit(RLIMIT_FSIZE, &lowered) == 0;
  }
  ~ScopedFileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &previous_);
    signal(SIGXFSZ, previous_handler_);
  }
  bool ok() const { return ok_; }

 private:
  rlimit previous_{};
  sighandler_t previous_handler_ = SIG_DFL;
  bool ok_ = false;
};

class SqliteStoreDiskTest : public ::testing::Test {
 protected:
  std::filesystem::path DbPath() const { return dir_.path() / "private" / "db" / "gallop.db"; }

  std::unique_ptr<SqliteStore> OpenStore(const SqliteStoreOptions& options = {}) {
    absl::StatusOr<std::unique_ptr<SqliteStore>> store =
        SqliteStore::Open(DbPath().string(), options);
    EXPECT_THAT(store, IsOk());
    return store.ok() ? *std::move(store) : nullptr;
  }

  gallop::testing::TempDir dir_;
};

TEST_F(SqliteStoreDiskTest, DatabaseLogAndFoldersAreCreatedPrivateUnderAPermissiveUmask) {
  ScopedUmask umask(022);
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  ASSERT_EQ(InsertBulky(*store, 0, 1, 100).second, absl::OkStatus());
  EXPECT_EQ(ModeOf(DbPath()), 0600u);
  EXPECT_EQ(ModeOf(DbPath().string() + "-wal"), 0600u);
  EXPECT_EQ(ModeOf(DbPath().string() + "-shm"), 0600u);
  EXPECT_EQ(ModeOf(DbPath().parent_path()), 0700u);
  EXPECT_EQ(ModeOf(DbPath().parent_path().parent_path()), 0700u);
}

TEST_F(SqliteStoreDiskTest, CommitsThatDoNotWaitForTheDiskAreKeptAcrossAReopen) {
  SqliteStoreOptions bulk;
  bulk.durable_commits = false;
  {
    auto store = OpenStore(bulk);
    ASSERT_NE(store, nullptr);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(InsertBulky(*store, i, 1, 100).second, absl::OkStatus());
    ASSERT_THAT(store->Close(), IsOk());
  }
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->CountAnimations(), 3);
}

TEST_F(SqliteStoreDiskTest, AnExistingDatabaseFileKeepsItsMode) {
  std::filesystem::create_directories(DbPath().parent_path());
  std::ofstream(DbPath()).close();  // an empty file is an empty database to SQLite
  std::filesystem::permissions(DbPath(), std::filesystem::perms(0640));
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(ModeOf(DbPath()), 0640u);
  EXPECT_EQ(ModeOf(DbPath().string() + "-wal"), 0640u);
}

TEST_F(SqliteStoreDiskTest, FullDatabaseIsResourceExhaustedNamingTheVolumeAndNoUploadLimit) {
  SqliteStoreOptions options;
  options.max_page_count = 100;  // 400 KB
  auto store = OpenStore(options);
  ASSERT_NE(store, nullptr);
  const auto [inserted, status] = InsertBulky(*store, 0, 100, 16 << 10);
  ASSERT_THAT(status,
              StatusIs(absl::StatusCode::kResourceExhausted,
                       AllOf(HasSubstr(absl::StrCat(
                                 "database or disk is full: free space on the volume holding '",
                                 DbPath().string(), "'")),
                             Not(HasSubstr("--max")))))
      << "100 x 64 KB fit in 400 KB";
  EXPECT_GT(inserted, 0);
  // The failed insert left nothing behind, and what was acknowledged stays readable.
  EXPECT_EQ(*store->CountAnimations(), inserted);
  EXPECT_EQ(store->Close(), absl::OkStatus());
  auto reopened = OpenStore();
  ASSERT_NE(reopened, nullptr);
  EXPECT_EQ(*reopened->CountAnimations(), inserted);
}

TEST_F(SqliteStoreDiskTest, WriteThatPassesTheFileSizeLimitIsReportedAsAFullDisk) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  std::pair<int, absl::Status> result;
  {
    ScopedFileSizeLimit limit(256 << 10);
    ASSERT_TRUE(limit.ok());
    result = InsertBulky(*store, 0, 100, 16 << 10);
  }
  const auto& [inserted, status] = result;
  ASSERT_THAT(status,
              StatusIs(absl::StatusCode::kResourceExhausted,
                       AllOf(HasSubstr("database or disk is full: free space on the volume"),
                             HasSubstr("ulimit -f"))))
      << "100 x 64 KB fit in a log of 256 KB";
  // Without the limit the store goes on.
  EXPECT_EQ(*store->CountAnimations(), inserted);
  EXPECT_EQ(InsertBulky(*store, 1000, 1, 16 << 10).second, absl::OkStatus());
}

TEST_F(SqliteStoreDiskTest, CloseReportsACheckpointTheDiskHasNoRoomForAndTheNextOpenRecovers) {
  // 40 animations (about 2.6 MB) copied into the database file; then 20 more in the log only.
  constexpr size_t kFrameBytes = 16 << 10;
  {
    auto store = OpenStore();
    ASSERT_NE(store, nullptr);
    ASSERT_EQ(InsertBulky(*store, 0, 40, kFrameBytes).second, absl::OkStatus());
    ASSERT_EQ(store->Close(), absl::OkStatus());
  }
  ASSERT_FALSE(std::filesystem::exists(DbPath().string() + "-wal"))
      << "a completed checkpoint at close leaves no log";
  const auto size = static_cast<rlim_t>(std::filesystem::file_size(DbPath()));
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  absl::Status closed;
  {
    // Room for the log of 20 more (1.3 MB) but not for the database file to take them in.
    ScopedFileSizeLimit limit(size + size / 4);
    ASSERT_TRUE(limit.ok());
    ASSERT_EQ(InsertBulky(*store, 100, 20, kFrameBytes).second, absl::OkStatus());
    closed = store->Close();
  }
  EXPECT_THAT(closed, StatusIs(absl::StatusCode::kResourceExhausted));
  EXPECT_THAT(closed.message(), HasSubstr(absl::StrCat("database '", DbPath().string(),
                                                       "': the checkpoint at close failed")));
  EXPECT_THAT(closed.message(), HasSubstr("database or disk is full"));
  EXPECT_THAT(closed.message(), HasSubstr(absl::StrCat("the write-ahead log '", DbPath().string(),
                                                       "-wal' keeps every committed transaction")));
  EXPECT_EQ(store->Close(), absl::OkStatus()) << "a second Close() has nothing to do";
  store.reset();
  EXPECT_TRUE(std::filesystem::exists(DbPath().string() + "-wal"));

  auto reopened = OpenStore();
  ASSERT_NE(reopened, nullptr);
  EXPECT_EQ(*reopened->CountAnimations(), 60);
  EXPECT_EQ(reopened->Close(), absl::OkStatus());
  EXPECT_FALSE(std::filesystem::exists(DbPath().string() + "-wal"));
}

TEST_F(SqliteStoreDiskTest, CloseReportsACheckpointAReaderOfAnotherConnectionHeldUp) {
  SqliteStoreOptions options;
  options.busy_timeout_ms = 50;
  auto store = OpenStore(options);
  ASSERT_NE(store, nullptr);
  ASSERT_EQ(InsertBulky(*store, 0, 1, 100).second, absl::OkStatus());
  sqlite3* reader = nullptr;
  ASSERT_EQ(sqlite3_open_v2(DbPath().c_str(), &reader, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(reader, "BEGIN; SELECT COUNT(*) FROM animations;", nullptr, nullptr, nullptr),
      SQLITE_OK);
  ASSERT_EQ(InsertBulky(*store, 1, 1, 100).second, absl::OkStatus());
  const absl::Status closed = store->Close();
  sqlite3_exec(reader, "COMMIT", nullptr, nullptr, nullptr);
  sqlite3_close(reader);
  EXPECT_THAT(closed, StatusIs(absl::StatusCode::kUnavailable));
  EXPECT_THAT(closed.message(), HasSubstr("-wal' keeps every committed transaction"));
  auto reopened = OpenStore();
  ASSERT_NE(reopened, nullptr);
  EXPECT_EQ(*reopened->CountAnimations(), 2);
}

}  // namespace
}  // namespace gallop::storage
