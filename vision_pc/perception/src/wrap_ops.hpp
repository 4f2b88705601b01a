#pragma once
// Filters with horizontal wrap-around for 360° panoramas (internal to the perception library).
#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace panohead::perception {

// OpenCV filters have no BORDER_WRAP: pad the columns by wrapping, filter, crop.
inline void wrap_sobel(const cv::Mat& src, cv::Mat& dst, int dx, int dy, bool wrap_x) {
  if (!wrap_x) {
    cv::Sobel(src, dst, CV_32F, dx, dy, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
    return;
  }
  cv::Mat padded, out;
  cv::copyMakeBorder(src, padded, 0, 0, 2, 2, cv::BORDER_WRAP);
  cv::Sobel(padded, out, CV_32F, dx, dy, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  out(cv::Rect(2, 0, src.cols, src.rows)).copyTo(dst);
}

// |∇I|² = gx² + gy² of wrap_sobel(src, ·, 1, 0 / 0, 1, true) (3×3 Sobel / 8, columns wrap, rows
// replicate) in one pass, without the padded copies and the two gradient images. Bit for bit the
// same for integer-valued images (grey levels: every sum and product is exact), within rounding
// otherwise.
inline void wrap_gradient_energy(const cv::Mat& src, cv::Mat& dst) {
  CV_Assert(src.type() == CV_32FC1 && src.cols >= 3 && dst.data != src.data);
  const int w = src.cols, h = src.rows;
  dst.create(src.size(), CV_32FC1);
  for (int i = 0; i < h; ++i) {
    const float* up = src.ptr<float>(std::max(i - 1, 0));
    const float* mid = src.ptr<float>(i);
    const float* dn = src.ptr<float>(std::min(i + 1, h - 1));
    float* d = dst.ptr<float>(i);
    const auto energy = [&](int jl, int j, int jr) {
      const float gx = ((up[jr] - up[jl]) + 2.f * (mid[jr] - mid[jl]) + (dn[jr] - dn[jl])) * 0.125f;
      const float gy = ((dn[jl] + 2.f * dn[j] + dn[jr]) - (up[jl] + 2.f * up[j] + up[jr])) * 0.125f;
      return gx * gx + gy * gy;
    };
    d[0] = energy(w - 1, 0, 1);
    for (int j = 1; j + 1 < w; ++j) d[j] = energy(j - 1, j, j + 1);
    d[w - 1] = energy(w - 2, w - 1, 0);
  }
}

inline cv::Mat wrap_pyr_down(const cv::Mat& src, bool wrap_x) {
  cv::Mat out;
  if (!wrap_x || src.cols % 2 != 0) {
    cv::pyrDown(src, out);
    return out;
  }
  cv::Mat padded;
  cv::copyMakeBorder(src, padded, 0, 0, 4, 4, cv::BORDER_WRAP);
  cv::pyrDown(padded, out);
  return out(cv::Rect(2, 0, src.cols / 2, out.rows)).clone();
}

}  // namespace panohead::perception
