#pragma once
// The newest value from one thread to another, with no lock and no wait on either side:
// a triple buffer. The writer never waits for a slow reader, the reader always gets the
// newest complete value, and values the reader had no time for are dropped, not queued
// (a pose 30 ms old is worth nothing once a newer one exists). This is how components at
// their own rates hand each other data (runtime/component.hpp): a frame loop that reads a
// Latest pays two atomic operations, never a lock.
//
// One writer thread and one reader thread; give each reader its own Latest.

#include <array>
#include <atomic>
#include <cstdint>
#include <utility>

namespace otrack {

template <class T>
class Latest {
 public:
  Latest() = default;
  Latest(const Latest&) = delete;
  Latest& operator=(const Latest&) = delete;

  // Writer: hands over a value (the one before it, unread, is dropped).
  void publish(T value) {
    slots_[back_] = std::move(value);
    const std::uint8_t before = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = before & kIndex;
    published_.fetch_add(1, std::memory_order_relaxed);
  }

  // Reader: the newest value, if one came since the last take(); else false and `out`
  // untouched.
  bool take(T& out) {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    const std::uint8_t before = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = before & kIndex;
    out = slots_[front_];
    return true;
  }

  // How many values were published (any thread; for status and tests).
  [[nodiscard]] std::uint64_t published() const { return published_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kIndex = 3, kFresh = 4;
  std::array<T, 3> slots_{};
  std::uint8_t back_ = 0;   // the writer's
  std::uint8_t front_ = 2;  // the reader's
  std::atomic<std::uint8_t> middle_{1};
  std::atomic<std::uint64_t> published_{0};
  static_assert(std::atomic<std::uint8_t>::is_always_lock_free);
};

}  // namespace otrack
