// The bytes that uploads in flight hold across the whole server (their Draco frames as received
// plus their decoded positions), bounded by --max-buffered-bytes so that many large uploads at
// once are refused instead of exhausting memory. Thread-safe.
#ifndef GALLOP_SERVER_UPLOAD_BUDGET_H_
#define GALLOP_SERVER_UPLOAD_BUDGET_H_

#include <atomic>
#include <cstdint>

namespace gallop::server {

class UploadBudget {
 public:
  // `capacity` in bytes, >= 1.
  explicit UploadBudget(int64_t capacity) : capacity_(capacity) {}

  // Takes `bytes` (>= 0) more; false, taking nothing, when that would pass the capacity.
  bool TryTake(int64_t bytes) {
    int64_t used = used_.load(std::memory_order_relaxed);
    do {
      if (bytes > capacity_ - used) return false;
    } while (!used_.compare_exchange_weak(used, used + bytes, std::memory_order_relaxed));
    return true;
  }
  // Gives back bytes taken earlier.
  void Give(int64_t bytes) { used_.fetch_sub(bytes, std::memory_order_relaxed); }

  int64_t capacity() const { return capacity_; }
  int64_t used() const { return used_.load(std::memory_order_relaxed); }

 private:
  const int64_t capacity_;
  std::atomic<int64_t> used_{0};
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_UPLOAD_BUDGET_H_
