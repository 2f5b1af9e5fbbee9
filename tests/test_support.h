// Helpers shared by the tests: where the real animations live, temporary directories, small
// graphs, and gmock matchers for absl::Status and absl::StatusOr.
#ifndef GALLOP_TESTS_TEST_SUPPORT_H_
#define GALLOP_TESTS_TEST_SUPPORT_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/graph.h"
#include "core/types.h"
#include "gmock/gmock.h"

namespace gallop::testing {

// The folder of real animations: $GALLOP_DATA_DIR if set, else ../shared/data beside the source
// tree; nullopt when neither holds horse-gallop.obj (tests then GTEST_SKIP with a message).
std::optional<std::filesystem::path> SharedDataDir();

// tests/testdata/<name> in the source tree: $GALLOP_SOURCE_DIR (set by ctest) if set, else the
// source directory this library was built from.
std::filesystem::path TestDataPath(const std::string& name);

// A loopback TCP port that was free a moment ago (bound to port 0 and released), for servers a
// test starts on a port it must know beforehand.
int FreeLoopbackPort();

// A fresh, empty directory under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The whole file as bytes; empty when it cannot be read.
std::string ReadTextFile(const std::filesystem::path& path);

// `arg` single-quoted for /bin/sh.
std::string ShellQuote(const std::string& arg);

struct CommandResult {
  int exit_code = -1;  // -1 when the command could not be started or did not exit normally
  std::string out;
  std::string err;
};

// Runs `prefix binary args...` through /bin/sh (`prefix`, e.g. "env -u VAR", is not quoted),
// stdout captured through a pipe and stderr through the file scratch/stderr.txt.
CommandResult RunCommand(const std::string& binary, const std::vector<std::string>& args,
                         const std::filesystem::path& scratch, const std::string& prefix = "");

struct HttpResponse {
  int status = 0;  // the status line's code, e.g. 200 or 404
  std::string body;
};

// GET `path` from http://127.0.0.1:`port` over a plain socket (HTTP/1.0, Connection: close; no
// redirect, no chunked encoding), waiting up to 10 s for each read. An error naming the step
// when the connection fails or the answer is not HTTP.
absl::StatusOr<HttpResponse> HttpGetLoopback(int port, const std::string& path);

// The triangles of a side x side vertex grid (vertex j * side + i at column i, row j), two per
// cell: 2 (side - 1)^2 triangles, counter-clockwise seen from +z.
TriangleMatrix GridTriangles(int side);

// A key-frame graph on `n` nodes of size 1. `edges` may name each pair in either order and more
// than once; they are normalised to u < v, sorted and deduplicated, as Graph requires. `kinds`
// has one letter per node, 'd' deformed and anything else rigid; nodes past its end are rigid.
Graph MakeGraph(int n, std::vector<std::pair<int32_t, int32_t>> edges, std::string_view kinds = "");

// How the matchers below read the status of a `T`: Read(const T&) returns the absl::Status (or
// something that binds to a const absl::Status&). Defined here for absl::Status and
// absl::StatusOr<T>; a header that brings in another status type specialises it for that type
// (tests/server/grpc_status_matchers.h: grpc::Status). Using a matcher on a type with no
// specialisation does not compile.
template <typename T>
struct StatusReader;
template <>
struct StatusReader<absl::Status> {
  static const absl::Status& Read(const absl::Status& status) { return status; }
};
template <typename T>
struct StatusReader<absl::StatusOr<T>> {
  static const absl::Status& Read(const absl::StatusOr<T>& status_or) { return status_or.status(); }
};

// The status of `value`, for the matchers below.
template <typename T>
decltype(auto) StatusOf(const T& value) {
  return StatusReader<T>::Read(value);
}

// Matches an OK status (any type StatusReader reads); a failure prints the status.
//   ASSERT_THAT(store->DeleteAnimation(id), IsOk());
MATCHER(IsOk, negation ? "is not OK" : "is OK") {
  const absl::Status& status = ::gallop::testing::StatusOf(arg);
  if (!status.ok()) *result_listener << "whose status is " << status;
  return status.ok();
}

// Matches a status (any type StatusReader reads) whose code is `code` and, in the two-argument
// form, whose message matches `message_matcher` (a string or a matcher of std::string).
//   EXPECT_THAT(Decode(blob), StatusIs(absl::StatusCode::kDataLoss, HasSubstr("truncated")));
MATCHER_P(StatusIs, code,
          std::string(negation ? "has a code other than " : "has code ") +
              absl::StatusCodeToString(code)) {
  const absl::Status& status = ::gallop::testing::StatusOf(arg);
  *result_listener << "whose status is " << status;
  return status.code() == code;
}
MATCHER_P2(StatusIs, code, message_matcher,
           std::string(negation ? "does not have " : "has ") + "code " +
               absl::StatusCodeToString(code) + " and a message that " +
               ::testing::DescribeMatcher<std::string>(message_matcher)) {
  const absl::Status& status = ::gallop::testing::StatusOf(arg);
  *result_listener << "whose status is " << status;
  if (status.code() != code) return false;
  return ::testing::ExplainMatchResult(message_matcher, std::string(status.message()),
                                       result_listener);
}

}  // namespace gallop::testing

#define GALLOP_REQUIRE_SHARED_DATA(var)                                      \
  const auto var##_opt = ::gallop::testing::SharedDataDir();                 \
  if (!var##_opt)                                                            \
    GTEST_SKIP() << "real animations not found: set GALLOP_DATA_DIR or put " \
                    "them in ../shared/data";                                \
  const std::filesystem::path var = *var##_opt

#endif  // GALLOP_TESTS_TEST_SUPPORT_H_
