#include "tests/test_support.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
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

int FreeLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  close(fd);
  return port;
}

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

absl::StatusOr<HttpResponse> HttpGetLoopback(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return absl::InternalError("HttpGetLoopback: socket() failed");
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{fd};
  timeval timeout{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    return absl::UnavailableError("HttpGetLoopback: cannot connect to 127.0.0.1:" +
                                  std::to_string(port));
  }
  const std::string request =
      "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  for (size_t sent = 0; sent < request.size();) {
    const ssize_t n = send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return absl::UnavailableError("HttpGetLoopback: send failed");
    sent += static_cast<size_t>(n);
  }
  std::string answer;
  char buffer[4096];
  for (ssize_t n; (n = recv(fd, buffer, sizeof buffer, 0)) != 0;) {
    if (n < 0) return absl::DeadlineExceededError("HttpGetLoopback: no answer within 10 s");
    answer.append(buffer, static_cast<size_t>(n));
  }
  // "HTTP/1.1 200 OK\r\n...\r\n\r\nbody"
  const size_t header_end = answer.find("\r\n\r\n");
  if (answer.rfind("HTTP/", 0) != 0 || header_end == std::string::npos ||
      answer.find(' ') == std::string::npos) {
    return absl::DataLossError("HttpGetLoopback: the answer is not HTTP: " + answer.substr(0, 80));
  }
  HttpResponse response;
  response.status = std::atoi(answer.c_str() + answer.find(' ') + 1);
  response.body = answer.substr(header_end + 4);
  return response;
}

}  // namespace gallop::testing
