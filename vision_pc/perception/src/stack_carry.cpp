// One map applied to several images (stack_carry.hpp).
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2: the x86-64 baseline, no -march needed
#endif
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "panohead/perception/stack_carry.hpp"

namespace panohead::perception {
namespace {

// A run of pixels whose taps all advance by one element per pixel (a smooth map: everywhere but
// where the integer part of the map jumps or wraps): there the sources are read as contiguous
// arrays and the loop vectorises. Offsets (elements into the source) of the first pixel's taps;
// a nearest run uses o00 only.
struct Run {
  int first, length;
  std::int32_t o00, o01, o10, o11;
};

// One row's taps, decoded once and applied to every frame of the stack: the bilinear weights, the
// wrapped source column and row of each pixel's first tap, the runs.
struct RowTaps {
  std::vector<float> w0, w1, w2, w3;
  std::vector<std::int16_t> col, row;
  std::vector<std::uint8_t> next;  // pixel continues the run of the one before (w + 1: a sentinel)
  std::vector<Run> runs, nearest_runs;
  explicit RowTaps(std::size_t w) : w0(w), w1(w), w2(w), w3(w), col(w), row(w), next(w + 1) {
    runs.reserve(w);
    nearest_runs.reserve(w);
  }
};

// cv::remap's BORDER_WRAP index (cv::borderInterpolate) of any position.
inline int wrap_index(int p, int n) { return p < 0 ? p - ((p - n + 1) / n) * n : (p >= n ? p % n : p); }

// The decoding loops are separate functions on restrict pointers and not inlined: so GCC
// vectorises them (it does not inside the carry's loop, nor through RowTaps' vectors).

[[gnu::noinline]] void bilinear_weights(const std::uint16_t* __restrict pf, int w, float* __restrict w0, float* __restrict w1,
                                        float* __restrict w2, float* __restrict w3) {
  // cv::remap's bilinear weights: products of multiples of 1/32, exact in float.
  constexpr int kTab = cv::INTER_TAB_SIZE;
  constexpr float kStep = 1.f / kTab;
  for (int j = 0; j < w; ++j) {
    const float fx = static_cast<float>(pf[j] & (kTab - 1)) * kStep, fy = static_cast<float>(pf[j] >> cv::INTER_BITS) * kStep;
    w0[j] = (1.f - fy) * (1.f - fx), w1[j] = (1.f - fy) * fx, w2[j] = fy * (1.f - fx), w3[j] = fy * fx;
  }
}

// Wrapped column and row of each (x, y) of the row (CV_16SC2), as cv::borderInterpolate's
// BORDER_WRAP: without a branch where every position is within one period of the image.
[[gnu::noinline]] void wrap_positions(const std::int16_t* __restrict pxy, int w, int h, std::int16_t* __restrict col,
                                      std::int16_t* __restrict row) {
  std::int16_t min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  for (int j = 0; j < w; ++j) {
    min_x = std::min(min_x, pxy[2 * j]), max_x = std::max(max_x, pxy[2 * j]);
    min_y = std::min(min_y, pxy[2 * j + 1]), max_y = std::max(max_y, pxy[2 * j + 1]);
  }
  if (min_x >= -w && max_x < 2 * w && min_y >= -h && max_y < 2 * h) {
    const auto w16 = static_cast<std::int16_t>(w), h16 = static_cast<std::int16_t>(h);
    for (int j = 0; j < w; ++j) {
      const std::int16_t x = pxy[2 * j], y = pxy[2 * j + 1];
      col[j] = static_cast<std::int16_t>(x + (x < 0 ? w16 : 0) - (x >= w16 ? w16 : 0));
      row[j] = static_cast<std::int16_t>(y + (y < 0 ? h16 : 0) - (y >= h16 ? h16 : 0));
    }
    return;
  }
  for (int j = 0; j < w; ++j) {
    col[j] = static_cast<std::int16_t>(wrap_index(pxy[2 * j], w));
    row[j] = static_cast<std::int16_t>(wrap_index(pxy[2 * j + 1], h));
  }
}

// next[j]: pixel j's taps are those of pixel j − 1 moved by one column, in the same rows; for the
// bilinear taps (`pair`) also its second column does not wrap to 0 (col = w − 1).
[[gnu::noinline]] void continuations(const std::int16_t* __restrict col, const std::int16_t* __restrict row, int w, bool pair,
                                     std::uint8_t* __restrict next) {
  const auto last = static_cast<std::int16_t>(pair ? w - 1 : w);
  next[0] = 0;
  for (int j = 1; j < w; ++j)
    next[j] = static_cast<std::uint8_t>((col[j] == col[j - 1] + 1) & (row[j] == row[j - 1]) & (col[j] != last));
  next[w] = 0;
}

void find_runs(const RowTaps& t, int w, int h, std::int32_t step, bool pair, std::vector<Run>& runs) {
  runs.clear();
  for (int j = 0; j < w;) {
    const auto* end = static_cast<const std::uint8_t*>(std::memchr(t.next.data() + j + 1, 0, static_cast<std::size_t>(w - j)));
    const int n = static_cast<int>(end - (t.next.data() + j));
    const auto q = static_cast<std::size_t>(j);
    const std::int32_t x0 = t.col[q], y0 = t.row[q] * step;
    if (pair) {
      const std::int32_t x1 = x0 + 1 < w ? x0 + 1 : 0, y1 = (t.row[q] + 1 < h ? t.row[q] + 1 : 0) * step;
      runs.push_back({j, n, y0 + x0, y0 + x1, y1 + x0, y1 + x1});
    } else {
      runs.push_back({j, n, y0 + x0, 0, 0, 0});
    }
    j += n;
  }
}

}  // namespace

void carry_stack_frames(std::span<const cv::Mat> gray_src, std::span<cv::Mat> gray_dst, std::span<const cv::Mat> mask_src,
                        std::span<cv::Mat> mask_dst, const cv::Mat& xy, const cv::Mat& frac, const cv::Mat& near_xy,
                        const cv::Mat& inside, float gain, float offset) {
  CV_Assert(gray_src.size() == gray_dst.size() && mask_src.size() == mask_dst.size());
  CV_Assert(xy.type() == CV_16SC2 && frac.type() == CV_16UC1 && inside.type() == CV_8UC1 && frac.size() == xy.size() &&
            inside.size() == xy.size());
  CV_Assert(mask_src.empty() || (near_xy.type() == CV_16SC2 && near_xy.size() == xy.size()));
  const int w = xy.cols, h = xy.rows;
  const cv::Mat* first_gray = gray_src.empty() ? nullptr : &gray_src[0];
  const cv::Mat* first_mask = mask_src.empty() ? nullptr : &mask_src[0];
  for (const auto& s : gray_src)
    CV_Assert(s.type() == CV_32FC1 && s.size() == xy.size() && s.step == first_gray->step);
  for (const auto& s : mask_src)
    CV_Assert(s.type() == CV_8UC1 && s.size() == xy.size() && s.step == first_mask->step);
  // Destinations are written in place when they are free to be (same size, not shared, not a
  // source): the stack's buffers are recycled from frame to frame instead of reallocated.
  const auto prepare = [](cv::Mat& dst, int rows, int cols, int type, std::span<const cv::Mat> sources) {
    bool reuse = !dst.empty() && dst.u != nullptr && dst.u->refcount == 1;
    for (const auto& s : sources) reuse = reuse && s.data != dst.data;
    if (!reuse) dst.release();
    dst.create(rows, cols, type);
  };
  for (auto& d : gray_dst) prepare(d, h, w, CV_32FC1, gray_src);
  for (auto& d : mask_dst) prepare(d, h, w, CV_8UC1, mask_src);
  const auto gray_step = static_cast<std::int32_t>(first_gray ? first_gray->step[0] / sizeof(float) : 0);
  const auto mask_step = static_cast<std::int32_t>(first_mask ? first_mask->step[0] : 0);
  constexpr float kUnseen = std::numeric_limits<float>::quiet_NaN();
  RowTaps t(static_cast<std::size_t>(w));
#if defined(__SSE2__)
  const __m128 gain4 = _mm_set1_ps(gain), offset4 = _mm_set1_ps(offset), unseen4 = _mm_set1_ps(kUnseen);
  const __m128i zero = _mm_setzero_si128();
#endif
  for (int i = 0; i < h; ++i) {
    const auto* pxy = xy.ptr<std::int16_t>(i);
    const auto* pf = frac.ptr<std::uint16_t>(i);
    const auto* pn = mask_src.empty() ? nullptr : near_xy.ptr<std::int16_t>(i);
    const auto* in = inside.ptr<std::uint8_t>(i);
    bilinear_weights(pf, w, t.w0.data(), t.w1.data(), t.w2.data(), t.w3.data());
    wrap_positions(pxy, w, h, t.col.data(), t.row.data());
    continuations(t.col.data(), t.row.data(), w, true, t.next.data());
    find_runs(t, w, h, gray_step, true, t.runs);
    if (pn) {
      wrap_positions(pn, w, h, t.col.data(), t.row.data());
      continuations(t.col.data(), t.row.data(), w, false, t.next.data());
      find_runs(t, w, h, mask_step, false, t.nearest_runs);
    }
    for (std::size_t k = 0; k < gray_src.size(); ++k) {
      const float* s = gray_src[k].ptr<float>(0);
      float* d = gray_dst[k].ptr<float>(i);
      for (const Run& r : t.runs) {
        const int j0 = r.first, n = r.length;
        const auto q0 = static_cast<std::size_t>(j0);
        const float *a = s + r.o00, *b = s + r.o01, *c = s + r.o10, *e = s + r.o11;
        const float *w0 = t.w0.data() + q0, *w1 = t.w1.data() + q0, *w2 = t.w2.data() + q0, *w3 = t.w3.data() + q0;
        const std::uint8_t* seen = in + j0;
        float* out = d + j0;
        // One pass in SSE2 (GCC vectorised the sample and the select only as two loops, storing
        // and reloading `out`): the same products and sums in the same order, then the select.
        int m = 0;
#if defined(__SSE2__)
        for (; m + 4 <= n; m += 4) {
          const __m128 s01 = _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(a + m), _mm_loadu_ps(w0 + m)),
                                        _mm_mul_ps(_mm_loadu_ps(b + m), _mm_loadu_ps(w1 + m)));
          const __m128 s012 = _mm_add_ps(s01, _mm_mul_ps(_mm_loadu_ps(c + m), _mm_loadu_ps(w2 + m)));
          const __m128 sample = _mm_add_ps(s012, _mm_mul_ps(_mm_loadu_ps(e + m), _mm_loadu_ps(w3 + m)));
          const __m128 value = _mm_add_ps(_mm_mul_ps(gain4, sample), offset4);
          std::int32_t seen4 = 0;
          std::memcpy(&seen4, seen + m, sizeof seen4);
          const __m128i seen32 = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(seen4), zero), zero);
          const __m128 unseen = _mm_castsi128_ps(_mm_cmpeq_epi32(seen32, zero));
          _mm_storeu_ps(out + m, _mm_or_ps(_mm_andnot_ps(unseen, value), _mm_and_ps(unseen, unseen4)));
        }
#endif
        for (; m < n; ++m) {
          const float sample = a[m] * w0[m] + b[m] * w1[m] + c[m] * w2[m] + e[m] * w3[m];
          out[m] = seen[m] ? gain * sample + offset : kUnseen;
        }
      }
    }
    for (std::size_t k = 0; k < mask_src.size(); ++k) {
      const std::uint8_t* s = mask_src[k].ptr<std::uint8_t>(0);
      std::uint8_t* d = mask_dst[k].ptr<std::uint8_t>(i);
      for (const Run& r : t.nearest_runs) std::memcpy(d + r.first, s + r.o00, static_cast<std::size_t>(r.length));
    }
  }
}

}  // namespace panohead::perception
