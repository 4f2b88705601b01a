#pragma once
// Filters with horizontal wrap-around for 360° panoramas (internal to the perception library).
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
