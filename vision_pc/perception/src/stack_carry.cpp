// One map applied to several images (stack_carry.hpp).
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "panohead/perception/stack_carry.hpp"

namespace panohead::perception {
namespace {

// One row's bilinear taps (element offsets into the source, weights) and nearest taps, decoded
// once and applied to every frame of the stack.
struct RowTaps {
  std::vector<std::int32_t> o00, o01, o10, o11, nearest;
  std::vector<float> w0, w1, w2, w3;
  // Runs of pixels whose four taps all advance by one element per pixel (a smooth map: everywhere
  // but where the integer part of the map jumps or wraps): there the sources are read as
  // contiguous arrays and the loop vectorises; (first pixel, length).
  std::vector<std::pair<int, int>> runs, nearest_runs;
  explicit RowTaps(std::size_t w) : o00(w), o01(w), o10(w), o11(w), nearest(w), w0(w), w1(w), w2(w), w3(w) {
    runs.reserve(w);
    nearest_runs.reserve(w);
  }
};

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
  // cv::remap's bilinear weights are products of multiples of 1/32, exact in float, summed in this
  // order; its BORDER_WRAP index is cv::borderInterpolate's (for the nearest tap too).
  constexpr int kTab = cv::INTER_TAB_SIZE;
  constexpr float kStep = 1.f / kTab;
  const auto wrap = [](int p, int n) { return p < 0 ? p - ((p - n + 1) / n) * n : (p >= n ? p % n : p); };
  const auto gray_step = static_cast<std::int32_t>(first_gray ? first_gray->step[0] / sizeof(float) : 0);
  const auto mask_step = static_cast<std::int32_t>(first_mask ? first_mask->step[0] : 0);
  constexpr float kUnseen = std::numeric_limits<float>::quiet_NaN();
  RowTaps t(static_cast<std::size_t>(w));
  for (int i = 0; i < h; ++i) {
    const auto* pxy = xy.ptr<std::int16_t>(i);
    const auto* pf = frac.ptr<std::uint16_t>(i);
    const auto* pn = mask_src.empty() ? nullptr : near_xy.ptr<std::int16_t>(i);
    const auto* in = inside.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j) {
      const auto q = static_cast<std::size_t>(j);
      const int sx = pxy[2 * j], sy = pxy[2 * j + 1];
      const float fx = static_cast<float>(pf[j] & (kTab - 1)) * kStep, fy = static_cast<float>(pf[j] >> cv::INTER_BITS) * kStep;
      t.w0[q] = (1.f - fy) * (1.f - fx), t.w1[q] = (1.f - fy) * fx, t.w2[q] = fy * (1.f - fx), t.w3[q] = fy * fx;
      const int x0 = wrap(sx, w), x1 = wrap(sx + 1, w), y0 = wrap(sy, h) * gray_step, y1 = wrap(sy + 1, h) * gray_step;
      t.o00[q] = y0 + x0, t.o01[q] = y0 + x1, t.o10[q] = y1 + x0, t.o11[q] = y1 + x1;
      t.nearest[q] = pn ? wrap(pn[2 * j + 1], h) * mask_step + wrap(pn[2 * j], w) : 0;
    }
    t.runs.clear();
    t.nearest_runs.clear();
    const auto next_in_run = [&t](std::size_t q) {
      return t.o00[q] == t.o00[q - 1] + 1 && t.o01[q] == t.o01[q - 1] + 1 && t.o10[q] == t.o10[q - 1] + 1 &&
             t.o11[q] == t.o11[q - 1] + 1;
    };
    for (int j = 0, n = 1; j < w; j += n, n = 1) {
      while (j + n < w && next_in_run(static_cast<std::size_t>(j + n))) ++n;
      t.runs.emplace_back(j, n);
    }
    for (int j = 0, n = 1; pn && j < w; j += n, n = 1) {
      while (j + n < w && t.nearest[static_cast<std::size_t>(j + n)] == t.nearest[static_cast<std::size_t>(j + n - 1)] + 1) ++n;
      t.nearest_runs.emplace_back(j, n);
    }
    for (std::size_t k = 0; k < gray_src.size(); ++k) {
      const float* s = gray_src[k].ptr<float>(0);
      float* d = gray_dst[k].ptr<float>(i);
      for (const auto& [j0, n] : t.runs) {
        const auto q0 = static_cast<std::size_t>(j0);
        const float *a = s + t.o00[q0], *b = s + t.o01[q0], *c = s + t.o10[q0], *e = s + t.o11[q0];
        const float *w0 = t.w0.data() + q0, *w1 = t.w1.data() + q0, *w2 = t.w2.data() + q0, *w3 = t.w3.data() + q0;
        const std::uint8_t* seen = in + j0;
        float* out = d + j0;
        // Two loops: GCC vectorises these, not the one with the select inside (nor the gathers).
        for (int m = 0; m < n; ++m) {
          const float sample = a[m] * w0[m] + b[m] * w1[m] + c[m] * w2[m] + e[m] * w3[m];
          out[m] = gain * sample + offset;
        }
        for (int m = 0; m < n; ++m) {
          const std::int32_t is_seen = seen[m];
          out[m] = is_seen ? out[m] : kUnseen;
        }
      }
    }
    for (std::size_t k = 0; k < mask_src.size(); ++k) {
      const std::uint8_t* s = mask_src[k].ptr<std::uint8_t>(0);
      std::uint8_t* d = mask_dst[k].ptr<std::uint8_t>(i);
      for (const auto& [j0, n] : t.nearest_runs) std::memcpy(d + j0, s + t.nearest[static_cast<std::size_t>(j0)], static_cast<std::size_t>(n));
    }
  }
}

}  // namespace panohead::perception
