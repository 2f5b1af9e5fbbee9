// Wall-clock stage timings, as every report of the project gives them.
#ifndef GALLOP_CORE_TIMING_H_
#define GALLOP_CORE_TIMING_H_

#include <chrono>

namespace gallop {

// Milliseconds of the steady clock since `start`.
inline double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace gallop

#endif  // GALLOP_CORE_TIMING_H_
