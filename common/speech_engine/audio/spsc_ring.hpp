#pragma once
// A lock-free single-producer single-consumer ring of trivially copyable items, the only
// channel between the audio callback and the rest of the program. Neither side ever
// blocks or allocates after construction.
#include <algorithm>
#include <atomic>
#include <bit>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <type_traits>

namespace avspeech {

template <typename T>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  // Capacity is rounded up to a power of two.
  explicit SpscRing(std::size_t capacity) : capacity_(std::bit_ceil(std::max<std::size_t>(capacity, 2))),
                                            mask_(capacity_ - 1), items_(std::make_unique<T[]>(capacity_)) {}

  std::size_t capacity() const { return capacity_; }

  // Producer side. Total items ever written: the ring's "write position".
  std::uint64_t write_position() const { return write_.load(std::memory_order_acquire); }
  std::size_t writable() const {
    return capacity_ - static_cast<std::size_t>(write_.load(std::memory_order_relaxed) -
                                                read_.load(std::memory_order_acquire));
  }
  std::size_t write(std::span<const T> items) {
    const std::uint64_t w = write_.load(std::memory_order_relaxed);
    const std::size_t n = std::min(items.size(), writable());
    for (std::size_t i = 0; i < n; ++i) items_[(w + i) & mask_] = items[i];
    write_.store(w + n, std::memory_order_release);
    return n;
  }
  bool push(const T& item) { return write(std::span<const T>(&item, 1)) == 1; }

  // Consumer side. Total items ever consumed: the ring's "read position".
  std::uint64_t read_position() const { return read_.load(std::memory_order_relaxed); }
  std::size_t readable() const {
    return static_cast<std::size_t>(write_.load(std::memory_order_acquire) - read_.load(std::memory_order_relaxed));
  }
  std::size_t read(std::span<T> out) {
    const std::uint64_t r = read_.load(std::memory_order_relaxed);
    const std::size_t n = std::min(out.size(), readable());
    for (std::size_t i = 0; i < n; ++i) out[i] = items_[(r + i) & mask_];
    read_.store(r + n, std::memory_order_release);
    return n;
  }
  const T* peek() const { return readable() > 0 ? &items_[read_position() & mask_] : nullptr; }
  std::optional<T> pop() {
    T item;
    if (read(std::span<T>(&item, 1)) == 0) return std::nullopt;
    return item;
  }
  // Drops items up to (not including) `position`, clamped to what has been written.
  void skip_to(std::uint64_t position) {
    const std::uint64_t w = write_.load(std::memory_order_acquire);
    const std::uint64_t r = read_.load(std::memory_order_relaxed);
    read_.store(std::clamp(position, r, w), std::memory_order_release);
  }

 private:
  const std::size_t capacity_;
  const std::size_t mask_;
  std::unique_ptr<T[]> items_;
  alignas(64) std::atomic<std::uint64_t> write_{0};
  alignas(64) std::atomic<std::uint64_t> read_{0};
};

}  // namespace avspeech
