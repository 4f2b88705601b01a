#pragma once
// Incremental-encoder signal generator for testing software quadrature decoders (SPEC §4):
// converts ×4 counter positions into the A/B (and index) line levels a 500-line encoder produces.
// Header-only, no allocation; include it from any test (target panohead_sim_quadrature).
//
// Gray sequence for increasing count (A leads B by 90°):  count mod 4 = 0 → (A,B) = (0,0),
// 1 → (1,0), 2 → (1,1), 3 → (0,1). Every count step changes exactly one line; a step that changes
// both lines is an illegal transition (a decoder must flag it).
// Index: high during the one count `index_count` (mod counts_per_rev), gated like a real encoder's
// Z channel (one quarter-line wide).
#include <cstddef>
#include <cstdint>
#include <span>

namespace panohead::sim {

struct QuadratureLevels {
  bool a = false;
  bool b = false;
  bool index = false;
  friend constexpr bool operator==(const QuadratureLevels&, const QuadratureLevels&) = default;
};

constexpr std::int64_t floor_mod(std::int64_t x, std::int64_t m) {
  const std::int64_t r = x % m;
  return r < 0 ? r + m : r;
}

// Line levels at ×4 count `count`. counts_per_rev ≤ 0 disables the index line.
constexpr QuadratureLevels quadrature_levels(std::int64_t count, std::int64_t counts_per_rev = 0,
                                             std::int64_t index_count = 0) {
  const auto phase = floor_mod(count, 4);
  QuadratureLevels l;
  l.a = phase == 1 || phase == 2;
  l.b = phase == 2 || phase == 3;
  l.index = counts_per_rev > 0 && floor_mod(count - index_count, counts_per_rev) == 0;
  return l;
}

// Calls emit(QuadratureLevels) once per count step from `from` (exclusive) to `to` (inclusive), in
// order of travel: |to − from| calls, each differing from the previous levels in exactly one of A/B.
template <class Emit>
constexpr void quadrature_edges(std::int64_t from, std::int64_t to, Emit&& emit, std::int64_t counts_per_rev = 0,
                                std::int64_t index_count = 0) {
  const std::int64_t dir = to >= from ? 1 : -1;
  for (std::int64_t c = from; c != to;) {
    c += dir;
    emit(quadrature_levels(c, counts_per_rev, index_count));
  }
}

// Span form: writes up to out.size() level pairs (the first steps of the travel) and returns how
// many steps the full travel has (|to − from|), so a caller can detect truncation.
inline std::size_t quadrature_edges(std::int64_t from, std::int64_t to, std::span<QuadratureLevels> out,
                                    std::int64_t counts_per_rev = 0, std::int64_t index_count = 0) {
  std::size_t n = 0;
  quadrature_edges(
      from, to,
      [&](const QuadratureLevels& l) {
        if (n < out.size()) out[n] = l;
        ++n;
      },
      counts_per_rev, index_count);
  return n;
}

}  // namespace panohead::sim
