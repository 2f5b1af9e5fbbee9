#include "tests/test_support.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <string>
#include <system_error>

namespace gallop::testing {

std::optional<std::filesystem::path> SharedDataDir() {
  std::vector<std::filesystem::path> candidates;
  if (const char* env = std::getenv("GALLOP_DATA_DIR"); env != nullptr && *env != '\0') {
    candidates.emplace_back(env);
  }
  candidates.push_back(std::filesystem::path(GALLOP_SOURCE_DIR) / ".." / "shared" / "data");
  for (const auto& dir : candidates) {
    std::error_code ec;
    if (std::filesystem::exists(dir / "horse-gallop.obj", ec)) {
      return std::filesystem::weakly_canonical(dir, ec);
    }
  }
  return std::nullopt;
}

std::filesystem::path TestDataPath(const std::string& name) {
  const char* env = std::getenv("GALLOP_SOURCE_DIR");
  const std::filesystem::path source = env != nullptr && *env != '\0'
                                           ? std::filesystem::path(env)
                                           : std::filesystem::path(GALLOP_SOURCE_DIR);
  return source / "tests" / "testdata" / name;
}

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("gallop-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace gallop::testing
