#pragma once
// Software ×4 quadrature decoder for direct A/B encoder lines (GPIO backend, SPEC §4).
//
// Gray sequence for increasing count (A leads B by 90°, as sim_motor's quadrature.hpp):
//   (A,B) = (0,0) → (1,0) → (1,1) → (0,1) → (0,0)
// Each sampled transition is +1, −1, 0 (no change) or illegal (both lines changed: at least one
// edge was missed, the direction is unknown). Illegal transitions leave the count unchanged and are
// counted; the owner turns a count above its threshold into an encoder fault.
#include <cstdint>

namespace panohead::neck {

class QuadratureDecoder {
 public:
  // First sample sets the phase without counting.
  void update(bool a, bool b) {
    const int state = (static_cast<int>(a) << 1) | static_cast<int>(b);
    if (!primed_) {
      primed_ = true;
      state_ = state;
      return;
    }
    const int step = kStep[state_][state];
    if (step == kIllegal) {
      ++missed_edges_;
    } else {
      count_ += step;
    }
    state_ = state;
  }
  // Forces the count (homing) without losing the line phase.
  void set_count(std::int64_t count) { count_ = count; }
  std::int64_t count() const { return count_; }
  std::uint64_t missed_edges() const { return missed_edges_; }
  void clear_missed_edges() { missed_edges_ = 0; }

 private:
  static constexpr int kIllegal = 2;
  // Index (A<<1 | B) of the Gray states in order of increasing count: 00, 10, 11, 01.
  // kStep[from][to]: +1 forward, −1 backward, 0 same state, kIllegal when both lines change.
  static constexpr int kStep[4][4] = {
      //  to: 00        01       10        11
      {0, -1, +1, kIllegal},  // from 00
      {+1, 0, kIllegal, -1},  // from 01
      {-1, kIllegal, 0, +1},  // from 10
      {kIllegal, +1, -1, 0},  // from 11
  };
  bool primed_ = false;
  int state_ = 0;
  std::int64_t count_ = 0;
  std::uint64_t missed_edges_ = 0;
};

}  // namespace panohead::neck
