#include "core/openmp_wait_policy.h"

#include <unistd.h>

#include <cstdlib>

namespace gallop {

void UsePassiveOpenMpWaitPolicy(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || std::getenv("GOMP_SPINCOUNT") != nullptr) {
    return;
  }
  // Set before the exec, so the new image sees it and returns here instead of looping.
  if (setenv("OMP_WAIT_POLICY", "passive", /*overwrite=*/0) != 0) return;
  execv("/proc/self/exe", argv);
}

}  // namespace gallop
