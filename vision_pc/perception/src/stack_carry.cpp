// The background stack's carry into the current frame (segmentation.hpp: carry_stack_frames).
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <limits>
#include <vector>

#include "panohead/perception/segmentation.hpp"

namespace panohead::perception {
namespace {

// One pixel's bilinear taps (element offsets into the source, weights) and nearest tap.
struct Taps {
  std::int32_t o00, o01, o10, o11, nearest;
  float w0, w1, w2, w3;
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
  std::vector<Taps> taps(static_cast<std::size_t>(w));  // one row: decoded once, applied to every frame
  for (int i = 0; i < h; ++i) {
    const auto* pxy = xy.ptr<std::int16_t>(i);
    const auto* pf = frac.ptr<std::uint16_t>(i);
    const auto* pn = mask_src.empty() ? nullptr : near_xy.ptr<std::int16_t>(i);
    const auto* in = inside.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j) {
      Taps& t = taps[static_cast<std::size_t>(j)];
      const int sx = pxy[2 * j], sy = pxy[2 * j + 1];
      const float fx = static_cast<float>(pf[j] & (kTab - 1)) * kStep, fy = static_cast<float>(pf[j] >> cv::INTER_BITS) * kStep;
      t.w0 = (1.f - fy) * (1.f - fx), t.w1 = (1.f - fy) * fx, t.w2 = fy * (1.f - fx), t.w3 = fy * fx;
      const int x0 = wrap(sx, w), x1 = wrap(sx + 1, w), y0 = wrap(sy, h) * gray_step, y1 = wrap(sy + 1, h) * gray_step;
      t.o00 = y0 + x0, t.o01 = y0 + x1, t.o10 = y1 + x0, t.o11 = y1 + x1;
      t.nearest = pn ? wrap(pn[2 * j + 1], h) * mask_step + wrap(pn[2 * j], w) : 0;
    }
    for (std::size_t k = 0; k < gray_src.size(); ++k) {
      const float* s = gray_src[k].ptr<float>(0);
      float* d = gray_dst[k].ptr<float>(i);
      for (int j = 0; j < w; ++j) {
        const Taps& t = taps[static_cast<std::size_t>(j)];
        const float sample = s[t.o00] * t.w0 + s[t.o01] * t.w1 + s[t.o10] * t.w2 + s[t.o11] * t.w3;
        d[j] = in[j] ? gain * sample + offset : kUnseen;
      }
    }
    for (std::size_t k = 0; k < mask_src.size(); ++k) {
      const std::uint8_t* s = mask_src[k].ptr<std::uint8_t>(0);
      std::uint8_t* d = mask_dst[k].ptr<std::uint8_t>(i);
      for (int j = 0; j < w; ++j) d[j] = s[taps[static_cast<std::size_t>(j)].nearest];
    }
  }
}

}  // namespace panohead::perception
