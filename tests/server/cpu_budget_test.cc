#include "server/cpu_budget.h"

#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::TempDir;

void Write(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

TEST(CpuBudgetTest, CgroupV2QuotaRoundsUpToWholeCores) {
  TempDir dir;
  Write(dir.path() / "cpu.max", "200000 100000\n");
  EXPECT_EQ(CgroupCpuLimit(dir.path()), 2);
  Write(dir.path() / "cpu.max", "150000 100000\n");  // docker run --cpus 1.5
  EXPECT_EQ(CgroupCpuLimit(dir.path()), 2);
  Write(dir.path() / "cpu.max", "50000 100000\n");
  EXPECT_EQ(CgroupCpuLimit(dir.path()), 1);
  Write(dir.path() / "cpu.max", "max 100000\n");
  EXPECT_EQ(CgroupCpuLimit(dir.path()), std::nullopt);
  Write(dir.path() / "cpu.max", "garbage\n");
  EXPECT_EQ(CgroupCpuLimit(dir.path()), std::nullopt);
}

TEST(CpuBudgetTest, CgroupV1QuotaAndNoLimit) {
  TempDir dir;
  EXPECT_EQ(CgroupCpuLimit(dir.path()), std::nullopt);  // no cgroup files at all
  Write(dir.path() / "cpu.cfs_quota_us", "300000\n");
  Write(dir.path() / "cpu.cfs_period_us", "100000\n");
  EXPECT_EQ(CgroupCpuLimit(dir.path()), 3);
  Write(dir.path() / "cpu.cfs_quota_us", "-1\n");
  EXPECT_EQ(CgroupCpuLimit(dir.path()), std::nullopt);
}

TEST(CpuBudgetTest, AvailableCoresIsBetweenOneAndTheMachinesCount) {
  const int cores = AvailableCores();
  EXPECT_GE(cores, 1);
  EXPECT_LE(cores, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
}

}  // namespace
}  // namespace gallop::server
