#include "server/allocator_reuse.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gallop::server {

bool ReuseFreedAnalysisBuffers(int arenas) {
#if defined(__GLIBC__)
  if (const char* tunables = std::getenv("GLIBC_TUNABLES");
      tunables != nullptr && std::strstr(tunables, "glibc.malloc.") != nullptr) {
    return false;
  }
  // Setting either turns glibc's adaptive thresholds off, so both are set.
  return mallopt(M_MMAP_THRESHOLD, kReuseMmapThreshold) == 1 &&
         mallopt(M_TRIM_THRESHOLD, kReuseTrimThreshold) == 1 &&
         mallopt(M_ARENA_MAX, std::max(1, arenas)) == 1;
#else
  (void)arenas;
  return false;
#endif
}

}  // namespace gallop::server
