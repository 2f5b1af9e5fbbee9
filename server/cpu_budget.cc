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

// Whole cores of a quota and a period given as text ("max" or another non-number: no limit).
std::optional<int> CoresOf(const std::string& quota_text, const std::string& period_text) {
  const std::optional<double> quota = ParseNumber(quota_text), period = ParseNumber(period_text);
  if (!quota || !period || !(*quota > 0) || !(*period > 0)) return std::nullopt;
  return std::max(1, static_cast<int>(std::ceil(*quota / *period - 1e-9)));
}

}  // namespace

std::optional<int> CgroupCpuLimit(const std::filesystem::path& cgroup_dir) {
  std::string quota, period;
  // cgroup v2: "QUOTA PERIOD" in one file; v1: one number in each of two files.
  if (ReadFields(cgroup_dir / "cpu.max", &quota, &period)) return CoresOf(quota, period);
  if (ReadFields(cgroup_dir / "cpu.cfs_quota_us", &quota, nullptr) &&
      ReadFields(cgroup_dir / "cpu.cfs_period_us", &period, nullptr)) {
    return CoresOf(quota, period);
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
