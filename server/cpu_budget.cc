#include "server/cpu_budget.h"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <thread>

namespace gallop::server {
namespace {

// Reads whitespace-separated fields of the first line of `file`; false when it cannot be read.
bool ReadFields(const std::filesystem::path& file, std::string* first, std::string* second) {
  std::ifstream in(file);
  if (!in) return false;
  in >> *first;
  if (second != nullptr) in >> *second;
  return !first->empty();
}

std::optional<int> CoresOf(double quota, double period) {
  if (!(quota > 0) || !(period > 0)) return std::nullopt;
  return std::max(1, static_cast<int>(std::ceil(quota / period - 1e-9)));
}

std::optional<double> ParseNumber(const std::string& text) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size()) return std::nullopt;
    return v;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

std::optional<int> CgroupCpuLimit(const std::filesystem::path& cgroup_dir) {
  std::string quota, period;
  if (ReadFields(cgroup_dir / "cpu.max", &quota, &period)) {
    if (quota == "max") return std::nullopt;
    const std::optional<double> q = ParseNumber(quota), p = ParseNumber(period);
    if (!q || !p) return std::nullopt;
    return CoresOf(*q, *p);
  }
  std::string v1_quota, v1_period;
  if (ReadFields(cgroup_dir / "cpu.cfs_quota_us", &v1_quota, nullptr) &&
      ReadFields(cgroup_dir / "cpu.cfs_period_us", &v1_period, nullptr)) {
    const std::optional<double> q = ParseNumber(v1_quota), p = ParseNumber(v1_period);
    if (!q || !p) return std::nullopt;
    return CoresOf(*q, *p);
  }
  return std::nullopt;
}

int AvailableCores() {
  int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) cores = std::max(1, CPU_COUNT(&set));
  if (const std::optional<int> limit = CgroupCpuLimit("/sys/fs/cgroup")) {
    cores = std::min(cores, *limit);
  }
  return cores;
}

}  // namespace gallop::server
