#include "../src/wrap_ops.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace panohead::perception {
namespace {

cv::Mat sobel_energy(const cv::Mat& img) {
  cv::Mat gx, gy;
  wrap_sobel(img, gx, 1, 0, true);
  wrap_sobel(img, gy, 0, 1, true);
  return gx.mul(gx) + gy.mul(gy);
}

TEST(WrapOps, GradientEnergyEqualsTheTwoWrappedSobelsBitForBitOnGreyLevels) {
  // Grey levels (integers 0..255 as float, what the segmentation feeds it): every sum is exact, so
  // the one-pass version must give the very numbers of wrap_sobel's, seam columns and edge rows too.
  cv::Mat grey8(37, 53, CV_8UC1), grey;
  cv::RNG(3).fill(grey8, cv::RNG::UNIFORM, 0, 256);
  grey8.convertTo(grey, CV_32F);
  cv::Mat got;
  wrap_gradient_energy(grey, got);
  const cv::Mat want = sobel_energy(grey);
  ASSERT_EQ(got.size(), want.size());
  for (int i = 0; i < grey.rows; ++i)
    for (int j = 0; j < grey.cols; ++j) ASSERT_EQ(got.at<float>(i, j), want.at<float>(i, j)) << i << "," << j;
  EXPECT_GT(cv::countNonZero(got), grey.total() / 2);
}

TEST(WrapOps, GradientEnergyOfNonIntegerImagesIsWithinRounding) {
  cv::Mat img(29, 41, CV_32FC1);
  cv::RNG(5).fill(img, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::Mat got;
  wrap_gradient_energy(img, got);
  const cv::Mat want = sobel_energy(img);
  for (int i = 0; i < img.rows; ++i)
    for (int j = 0; j < img.cols; ++j)
      ASSERT_NEAR(got.at<float>(i, j), want.at<float>(i, j), 1e-5 * (1.0 + want.at<float>(i, j))) << i << "," << j;
}

}  // namespace
}  // namespace panohead::perception
