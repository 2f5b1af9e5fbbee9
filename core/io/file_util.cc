#include "core/io/file_util.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <memory>
#include <system_error>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace gallop {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

absl::StatusOr<std::string> ReadFileToString(const std::filesystem::path& file) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(status)) {
    return absl::NotFoundError(absl::StrCat(file.string(), ": no such file"));
  }
  if (std::filesystem::is_directory(status)) {
    return absl::InvalidArgumentError(absl::StrCat(file.string(), ": is a directory, not a file"));
  }
  FilePtr f(std::fopen(file.c_str(), "rb"));
  if (f == nullptr) {
    return absl::ErrnoToStatus(errno, absl::StrCat(file.string(), ": cannot open"));
  }
  std::string data;
  const uintmax_t size = std::filesystem::file_size(file, ec);
  if (!ec) data.reserve(static_cast<size_t>(size));
  char buffer[1 << 16];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f.get())) > 0) data.append(buffer, n);
  if (std::ferror(f.get())) {
    return absl::ErrnoToStatus(errno, absl::StrCat(file.string(), ": read failed"));
  }
  return data;
}

absl::Status WriteStringToFile(const std::filesystem::path& file, absl::string_view data) {
  FilePtr f(std::fopen(file.c_str(), "wb"));
  if (f == nullptr) {
    return absl::ErrnoToStatus(errno, absl::StrCat(file.string(), ": cannot create"));
  }
  if (std::fwrite(data.data(), 1, data.size(), f.get()) != data.size()) {
    return absl::ErrnoToStatus(errno, absl::StrCat(file.string(), ": write failed"));
  }
  // fclose flushes; a failure there (disk full) must not be reported as success.
  if (std::fclose(f.release()) != 0) {
    return absl::ErrnoToStatus(errno, absl::StrCat(file.string(), ": write failed"));
  }
  return absl::OkStatus();
}

std::optional<int64_t> LastNumberIn(absl::string_view name) {
  size_t end = name.size();
  while (end > 0 && !absl::ascii_isdigit(static_cast<unsigned char>(name[end - 1]))) --end;
  if (end == 0) return std::nullopt;
  size_t begin = end;
  while (begin > 0 && absl::ascii_isdigit(static_cast<unsigned char>(name[begin - 1]))) --begin;
  int64_t value = 0;
  for (size_t i = begin; i < end; ++i) {
    const int digit = name[i] - '0';
    if (value > (INT64_MAX - digit) / 10) return std::nullopt;
    value = value * 10 + digit;
  }
  return value;
}

bool HasExtension(const std::filesystem::path& file, absl::string_view extension) {
  return absl::EqualsIgnoreCase(file.extension().string(), extension);
}

absl::StatusOr<std::vector<std::filesystem::path>> ListFramesByNumber(
    const std::filesystem::path& dir, absl::string_view extension) {
  std::error_code ec;
  const auto status = std::filesystem::status(dir, ec);
  if (!std::filesystem::exists(status)) {
    return absl::NotFoundError(absl::StrCat(dir.string(), ": no such folder"));
  }
  if (!std::filesystem::is_directory(status)) {
    return absl::InvalidArgumentError(absl::StrCat(dir.string(), ": is not a folder"));
  }
  std::vector<std::pair<int64_t, std::filesystem::path>> numbered;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec) || !HasExtension(it->path(), extension)) continue;
    const std::optional<int64_t> number = LastNumberIn(it->path().stem().string());
    if (!number) {
      return absl::InvalidArgumentError(
          absl::StrCat(it->path().string(), ": no frame number in the file name"));
    }
    numbered.emplace_back(*number, it->path());
  }
  if (ec) {
    return absl::ErrnoToStatus(ec.value(), absl::StrCat(dir.string(), ": cannot list"));
  }
  if (numbered.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(dir.string(), ": holds no ", extension, " files"));
  }
  std::sort(numbered.begin(), numbered.end());
  for (size_t i = 1; i < numbered.size(); ++i) {
    if (numbered[i].first == numbered[i - 1].first) {
      return absl::InvalidArgumentError(absl::StrCat(
          numbered[i - 1].second.string(), " and ", numbered[i].second.filename().string(),
          " both carry frame number ", numbered[i].first));
    }
  }
  std::vector<std::filesystem::path> files;
  files.reserve(numbered.size());
  for (auto& [number, file] : numbered) files.push_back(std::move(file));
  return files;
}

absl::Status PrepareEmptyFrameFolder(const std::filesystem::path& dir,
                                     absl::string_view extension) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::ErrnoToStatus(ec.value(), absl::StrCat(dir.string(), ": cannot create"));
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (HasExtension(it->path(), extension)) {
      return absl::FailedPreconditionError(
          absl::StrCat(dir.string(), ": already holds ", it->path().filename().string(),
                       "; write an animation into a folder without ", extension, " files"));
    }
  }
  if (ec) return absl::ErrnoToStatus(ec.value(), absl::StrCat(dir.string(), ": cannot list"));
  return absl::OkStatus();
}

absl::StatusOr<ObjCachePaths> ObjAndCachePaths(const std::filesystem::path& obj_or_cache,
                                               absl::string_view cache_extension) {
  if (!HasExtension(obj_or_cache, ".obj") && !HasExtension(obj_or_cache, cache_extension)) {
    return absl::InvalidArgumentError(
        absl::StrCat(obj_or_cache.string(), ": expected an .obj or ", cache_extension, " file"));
  }
  ObjCachePaths paths{obj_or_cache, obj_or_cache};
  paths.obj.replace_extension(".obj");
  paths.cache.replace_extension(std::string(cache_extension));
  return paths;
}

}  // namespace gallop
