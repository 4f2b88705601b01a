#pragma once
// Lock-free hand-off between the non-RT DDS thread and the RT control thread (SPEC §4).
//   SpscQueue<T, N>: bounded single-producer single-consumer ring (commands in, replies out);
//                    push/pop never block, never allocate; push fails when full.
//   SeqLock<T>:      latest-value mailbox for one writer (RT: telemetry) and one reader; the writer
//                    never waits; the reader retries while a write is in progress.
// T must be trivially copyable.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstring>
#include <type_traits>

namespace panohead::neck {

template <class T, std::size_t N>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>);
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  bool push(const T& v) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == N) return false;
    slots_[head & (N - 1)] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  bool pop(T& out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    out = slots_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

 private:
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::array<T, N> slots_{};
};

template <class T>
class SeqLock {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  void write(const T& v) {
    const unsigned s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    copy_in(v);
    std::atomic_thread_fence(std::memory_order_release);
    seq_.store(s + 2, std::memory_order_relaxed);
  }
  // False when nothing was ever written.
  bool read(T& out) const {
    for (;;) {
      const unsigned s0 = seq_.load(std::memory_order_acquire);
      if (s0 == 0) return false;
      if (s0 & 1u) continue;
      copy_out(out);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s0) return true;
    }
  }

 private:
  // Word-wise relaxed atomic copies keep the racy read defined behaviour (and TSan-clean).
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(unsigned long) - 1) / sizeof(unsigned long);
  void copy_in(const T& v) {
    std::array<unsigned long, kWords> tmp{};
    std::memcpy(tmp.data(), &v, sizeof(T));
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(tmp[i], std::memory_order_relaxed);
  }
  void copy_out(T& out) const {
    std::array<unsigned long, kWords> tmp{};
    for (std::size_t i = 0; i < kWords; ++i) tmp[i] = words_[i].load(std::memory_order_relaxed);
    std::memcpy(static_cast<void*>(&out), tmp.data(), sizeof(T));
  }
  std::atomic<unsigned> seq_{0};
  std::array<std::atomic<unsigned long>, kWords> words_{};
};

}  // namespace panohead::neck
