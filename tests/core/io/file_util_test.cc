#include "core/io/file_util.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(FileUtilTest, LastNumberInNameIsTheFrameNumber) {
  EXPECT_EQ(LastNumberIn("frame_10"), 10);
  EXPECT_EQ(LastNumberIn("walk2_frame007"), 7);
  EXPECT_EQ(LastNumberIn("42"), 42);
  EXPECT_EQ(LastNumberIn("pose3b"), 3);
  EXPECT_EQ(LastNumberIn("rest"), std::nullopt);
  EXPECT_EQ(LastNumberIn("f99999999999999999999"), std::nullopt);
}

TEST(FileUtilTest, ListsFramesNumericallyAndIgnoresOtherExtensions) {
  testing::TempDir dir;
  for (const char* name : {"f_10.drc", "f_9.DRC", "f_100.drc", "f_1.obj", "readme.md"}) {
    ASSERT_THAT(WriteStringToFile(dir.path() / name, "x"), IsOk());
  }
  std::filesystem::create_directories(dir.path() / "f_0.drc");  // a folder, not a frame
  auto files = ListFramesByNumber(dir.path(), ".drc");
  ASSERT_THAT(files, IsOk());
  std::vector<std::string> names;
  for (const auto& f : *files) names.push_back(f.filename().string());
  EXPECT_THAT(names, ElementsAre("f_9.DRC", "f_10.drc", "f_100.drc"));
}

TEST(FileUtilTest, ReadingAMissingFileIsNotFoundNamingIt) {
  testing::TempDir dir;
  auto data = ReadFileToString(dir.path() / "gone.bin");
  EXPECT_THAT(data, StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(std::string(data.status().message()), HasSubstr("gone.bin"));
  EXPECT_THAT(ReadFileToString(dir.path()), StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace gallop
