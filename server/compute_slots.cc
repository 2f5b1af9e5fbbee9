#include "server/compute_slots.h"

#include <algorithm>
#include <cassert>

namespace gallop::server {

ComputeSlots::ComputeSlots(int slots) : slots_(std::max(1, slots)) {}

ComputeSlots::Lease& ComputeSlots::Lease::operator=(Lease&& other) noexcept {
  if (this != &other) {
    if (owner_ != nullptr) owner_->Release();
    owner_ = other.owner_;
    other.owner_ = nullptr;
  }
  return *this;
}

ComputeSlots::Lease::~Lease() {
  if (owner_ != nullptr) owner_->Release();
}

absl::Status ComputeSlots::Acquire(absl::Time deadline, const std::function<bool()>& cancelled,
                                   Lease* lease) {
  absl::MutexLock lock(&mu_);
  const auto free = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return in_use_ < slots_; };
  while (!free()) {
    if (cancelled && cancelled())
      return absl::CancelledError("cancelled while waiting for a worker");
    const absl::Time now = absl::Now();
    if (now >= deadline) {
      return absl::DeadlineExceededError("deadline passed while waiting for a worker");
    }
    mu_.AwaitWithDeadline(absl::Condition(&free), std::min(deadline, now + absl::Milliseconds(50)));
  }
  ++in_use_;
  *lease = Lease(this);
  return absl::OkStatus();
}

int ComputeSlots::in_use() const {
  absl::MutexLock lock(&mu_);
  return in_use_;
}

void ComputeSlots::Release() {
  absl::MutexLock lock(&mu_);
  assert(in_use_ > 0);  // every Release pairs with one successful Acquire
  --in_use_;
}

}  // namespace gallop::server
