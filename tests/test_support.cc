#include "tests/test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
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

std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string ShellQuote(const std::string& arg) {
  std::string q = "'";
  for (char c : arg) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  q.push_back('\'');
  return q;
}

CommandResult RunCommand(const std::string& binary, const std::vector<std::string>& args,
                         const std::filesystem::path& scratch, const std::string& prefix) {
  const std::filesystem::path err = scratch / "stderr.txt";
  std::string command = prefix.empty() ? "" : prefix + " ";
  command.append(ShellQuote(binary));
  for (const std::string& a : args) {
    command.push_back(' ');
    command.append(ShellQuote(a));
  }
  command.append(" 2>");
  command.append(ShellQuote(err.string()));
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.out.append(buffer, n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.err = ReadTextFile(err);
  return result;
}

TriangleMatrix GridTriangles(int side) {
  TriangleMatrix triangles(2 * (side - 1) * (side - 1), 3);
  int t = 0;
  for (int j = 0; j + 1 < side; ++j) {
    for (int i = 0; i + 1 < side; ++i) {
      const int a = j * side + i, b = a + 1, c = a + side, d = c + 1;
      triangles.row(t++) << a, b, d;
      triangles.row(t++) << a, d, c;
    }
  }
  return triangles;
}

Graph MakeGraph(int n, std::vector<std::pair<int32_t, int32_t>> edges, std::string_view kinds) {
  Graph g;
  g.kinds.assign(n, NodeKind::kRigid);
  for (int i = 0; i < n && i < static_cast<int>(kinds.size()); ++i) {
    if (kinds[i] == 'd') g.kinds[i] = NodeKind::kDeformed;
  }
  g.sizes.assign(n, 1);
  for (auto& [u, v] : edges) {
    if (u > v) std::swap(u, v);
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  g.edges = std::move(edges);
  return g;
}

}  // namespace gallop::testing
