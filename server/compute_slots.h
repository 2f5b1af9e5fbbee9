// A counting semaphore over the CPU-heavy part of requests (Draco decoding, the analysis,
// labelling): at most `slots` run at once, the rest wait their turn. It bounds the server's peak
// memory and keeps a burst of uploads from oversubscribing the cores; cheap rpcs never take a
// slot. The waiting honours the caller's deadline and cancellation.
#ifndef GALLOP_SERVER_COMPUTE_SLOTS_H_
#define GALLOP_SERVER_COMPUTE_SLOTS_H_

#include <functional>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace gallop::server {

class ComputeSlots {
 public:
  // slots >= 1.
  explicit ComputeSlots(int slots);
  ComputeSlots(const ComputeSlots&) = delete;
  ComputeSlots& operator=(const ComputeSlots&) = delete;

  // Holds one slot from a successful Acquire() until destruction.
  class Lease {
   public:
    Lease() = default;
    Lease(Lease&& other) noexcept : owner_(other.owner_) { other.owner_ = nullptr; }
    Lease& operator=(Lease&& other) noexcept;
    ~Lease();

   private:
    friend class ComputeSlots;
    explicit Lease(ComputeSlots* owner) : owner_(owner) {}
    ComputeSlots* owner_ = nullptr;
  };

  // Waits for a free slot until `deadline` (DEADLINE_EXCEEDED) or until `cancelled()` turns true
  // (CANCELLED; polled every 50 ms). The lease must not outlive this object.
  absl::Status Acquire(absl::Time deadline, const std::function<bool()>& cancelled, Lease* lease);

  int slots() const { return slots_; }
  // Slots held now (for diagnostics).
  int in_use() const;

 private:
  void Release();

  const int slots_;
  mutable absl::Mutex mu_;
  int in_use_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_COMPUTE_SLOTS_H_
