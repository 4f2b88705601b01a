#pragma once
// Order statistics of sample buffers (internal to the perception library).
#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <vector>

namespace panohead::perception {

// The value std::nth_element(v.begin(), v.begin() + k, v.end()) puts at k (k < v.size()), for
// values ≥ 0 (an absolute difference; −0 counts as 0): their bit patterns order as the values do, so
// one histogram of the top bits finds the bucket holding the k-th value and only that bucket
// (≈ 1/30 of a noise σ's samples) is partially sorted. Reorders v.
inline float kth_smallest_nonnegative(std::vector<float>& v, std::size_t k) {
  constexpr int kShift = 20;  // bits 20–30: the exponent and 3 mantissa bits, 2048 buckets
  const auto bucket = [](float x) { return (std::bit_cast<std::uint32_t>(x) & 0x7fffffffu) >> kShift; };
  std::array<std::uint32_t, (0x7fffffffu >> kShift) + 1> count{};
  for (const float x : v) ++count[bucket(x)];
  std::uint32_t b = 0;
  std::size_t below = 0;
  while (below + count[b] <= k) below += count[b++];
  std::size_t n = 0;  // the bucket's values to the front (n ≤ i: nothing unread is overwritten)
  for (std::size_t i = 0; i < v.size(); ++i)
    if (bucket(v[i]) == b) v[n++] = v[i];
  const auto kth = v.begin() + static_cast<std::ptrdiff_t>(k - below);
  std::nth_element(v.begin(), kth, v.begin() + static_cast<std::ptrdiff_t>(n));
  return *kth;
}

}  // namespace panohead::perception
