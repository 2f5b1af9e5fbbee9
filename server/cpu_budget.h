// How many cores this process may use: what sizes gallopd's analysis slots and search threads.
// std::thread::hardware_concurrency() counts the machine's cores, but a container limited to
// two CPUs on a 64-core host (docker run --cpus 2) gets two cores' worth of time: one thread per
// host core would then mostly wait for its turn.
#ifndef GALLOP_SERVER_CPU_BUDGET_H_
#define GALLOP_SERVER_CPU_BUDGET_H_

#include <filesystem>
#include <optional>

namespace gallop::server {

// Cores' worth of CPU time the cgroup at `cgroup_dir` allows per period, rounded up: cgroup v2's
// cpu.max ("QUOTA PERIOD", or "max PERIOD" for no limit), else cgroup v1's cpu.cfs_quota_us /
// cpu.cfs_period_us (a quota of -1: no limit). nullopt when there is no limit or no such file.
std::optional<int> CgroupCpuLimit(const std::filesystem::path& cgroup_dir);

// Cores available to this process: the CPUs of its affinity mask (sched_getaffinity), capped by
// the CPU limit of the cgroup the process is in (CgroupCpuLimit of /sys/fs/cgroup, the path
// containers mount their own cgroup at). At least 1.
int AvailableCores();

}  // namespace gallop::server

#endif  // GALLOP_SERVER_CPU_BUDGET_H_
