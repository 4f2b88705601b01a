#pragma once
// Row dot products of Motion2D's normal equations (internal to the perception library).
#include <array>
#include <cstddef>
#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2: the x86-64 baseline, no -march needed
#endif

namespace panohead::perception {

// out[m] = Σ_t a[t]·b[m][t] for N arrays b[m] in one pass over a. Each sum keeps 8 independent
// partial sums (element t goes to partial t mod 8, in t order), then adds the tail t ≥ 8·⌊n/8⌋ in
// order and the 8 partials in order: a fixed summation order, so the result does not depend on
// how the loop is vectorised. This plain loop is dots() on targets without SSE2 and its reference
// (bit for bit) in the tests.
template <int N>
inline void dots_plain(const float* __restrict a, const std::array<const float*, N>& b, std::size_t n, float* out) {
  float acc[N][8] = {};
  std::size_t t = 0;
  for (; t + 8 <= n; t += 8)
    for (int m = 0; m < N; ++m)
      for (int l = 0; l < 8; ++l) acc[m][l] += a[t + l] * b[static_cast<std::size_t>(m)][t + l];
  for (int m = 0; m < N; ++m) {
    float sum = 0.f;
    for (std::size_t u = t; u < n; ++u) sum += a[u] * b[static_cast<std::size_t>(m)][u];
    for (float v : acc[m]) sum += v;
    out[m] = sum;
  }
}

// dots_plain's sums with the partials held in SSE registers (GCC's own vectorisation of the plain
// loop kept them in a stack array: a store and reload per step, perf); a product and a sum are the
// same IEEE operations as the plain loop's (SSE2 has no FMA to contract into).
template <int N>
inline void dots(const float* __restrict a, const std::array<const float*, N>& b, std::size_t n, float* out) {
#if !defined(__SSE2__)
  dots_plain<N>(a, b, n, out);  // other targets (an ARM board)
#else
  __m128 lo[N], hi[N];
  for (int m = 0; m < N; ++m) lo[m] = _mm_setzero_ps(), hi[m] = _mm_setzero_ps();
  std::size_t t = 0;
  for (; t + 8 <= n; t += 8) {
    const __m128 a_lo = _mm_loadu_ps(a + t), a_hi = _mm_loadu_ps(a + t + 4);
    for (int m = 0; m < N; ++m) {
      const float* bm = b[static_cast<std::size_t>(m)];
      lo[m] = _mm_add_ps(lo[m], _mm_mul_ps(a_lo, _mm_loadu_ps(bm + t)));
      hi[m] = _mm_add_ps(hi[m], _mm_mul_ps(a_hi, _mm_loadu_ps(bm + t + 4)));
    }
  }
  for (int m = 0; m < N; ++m) {
    float sum = 0.f;
    for (std::size_t u = t; u < n; ++u) sum += a[u] * b[static_cast<std::size_t>(m)][u];
    alignas(16) float partial[8];
    _mm_store_ps(partial, lo[m]);
    _mm_store_ps(partial + 4, hi[m]);
    for (float v : partial) sum += v;
    out[m] = sum;
  }
#endif
}

}  // namespace panohead::perception
