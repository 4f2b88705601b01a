#include "../src/wrap_ops.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "panohead/perception/segmentation.hpp"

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

TEST(WrapOps, EdgeImagesEqualTwoWrappedSobelsOfTheZeroPatchedImageBitForBit) {
  // edge_images pads once for both gradients and patches NaN in the padded copy: the same numbers
  // as the clone, cv::patchNaNs, two wrap_sobel and cv::magnitude it replaced, on a non-integer
  // image (a median background) with NaN (unseen) samples, at the seam too.
  cv::Mat img(31, 53, CV_32FC1);
  cv::RNG rng(23);
  rng.fill(img, cv::RNG::UNIFORM, 0.0, 255.0);
  for (int k = 0; k < 40; ++k) img.at<float>(rng.uniform(0, img.rows), rng.uniform(0, img.cols)) = std::numeric_limits<float>::quiet_NaN();
  img.col(0).setTo(std::numeric_limits<float>::quiet_NaN());
  img.at<float>(4, img.cols - 1) = std::numeric_limits<float>::quiet_NaN();
  cv::Mat zeroed = img.clone(), gx, gy, want;
  cv::patchNaNs(zeroed, 0.0);
  wrap_sobel(zeroed, gx, 1, 0, true);
  wrap_sobel(zeroed, gy, 0, 1, true);
  cv::magnitude(gx, gy, want);
  const EdgeImages got = edge_images(img);
  for (const cv::Mat* m : {&got.dx, &got.dy, &got.magnitude}) {
    ASSERT_EQ(m->type(), CV_32FC1);
    ASSERT_EQ(m->size(), img.size());
  }
  for (int i = 0; i < img.rows; ++i)
    for (int j = 0; j < img.cols; ++j) {
      ASSERT_EQ(got.dx.at<float>(i, j), gx.at<float>(i, j)) << i << "," << j;
      ASSERT_EQ(got.dy.at<float>(i, j), gy.at<float>(i, j)) << i << "," << j;
      ASSERT_EQ(got.magnitude.at<float>(i, j), want.at<float>(i, j)) << i << "," << j;
    }
}

}  // namespace
}  // namespace panohead::perception
