#include "server/allocator_reuse.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdlib>

namespace gallop::server {
namespace {

// Minor page faults taken while a fresh `bytes`-byte block is allocated, written page by page
// and freed.
long FaultsWritingABlock(size_t bytes) {
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  volatile char* block = static_cast<volatile char*>(std::malloc(bytes));
  for (size_t i = 0; i < bytes; i += 4096) block[i] = 1;
  std::free(const_cast<char*>(block));
  getrusage(RUSAGE_SELF, &after);
  return after.ru_minflt - before.ru_minflt;
}

TEST(AllocatorReuseTest, AFreedAnalysisSizedBlockIsReusedWithoutNewPageFaults) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizer's allocator stands in for glibc's";
#endif
  ASSERT_TRUE(ReuseFreedAnalysisBuffers(2));
  // A strain field of a 48-frame, 17k-triangle clip is 3.2 MB; glibc's defaults would map and
  // unmap a block of this size on every allocation.
  constexpr size_t kBytes = 8 << 20;
  const long first = FaultsWritingABlock(kBytes);
  const long second = FaultsWritingABlock(kBytes);
  EXPECT_GT(first, 256) << "fresh pages fault once each";
  EXPECT_LT(second, first / 8) << "first " << first << ", second " << second;
}

}  // namespace
}  // namespace gallop::server
