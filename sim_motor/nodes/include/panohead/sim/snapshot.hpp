#pragma once
// Hand-over of a trivially-copyable value between the plant thread and the Modbus thread. The
// plant thread only ever try_lock()s, outside its step: when the other side holds the lock it
// keeps its previous copy (reads) or publishes next period (writes), so it never blocks.
#include <mutex>
#include <type_traits>

namespace panohead::sim {

template <class T>
class Snapshot {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  void store(const T& v) {
    std::lock_guard<std::mutex> g(m_);
    value_ = v;
  }
  T load() const {
    std::lock_guard<std::mutex> g(m_);
    return value_;
  }
  bool try_store(const T& v) {
    std::unique_lock<std::mutex> g(m_, std::try_to_lock);
    if (!g.owns_lock()) return false;
    value_ = v;
    return true;
  }
  bool try_load(T& out) const {
    std::unique_lock<std::mutex> g(m_, std::try_to_lock);
    if (!g.owns_lock()) return false;
    out = value_;
    return true;
  }

 private:
  mutable std::mutex m_;
  T value_{};
};

}  // namespace panohead::sim
