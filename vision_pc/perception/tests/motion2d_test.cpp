#include "panohead/perception/motion2d.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "synthetic.hpp"

namespace panohead::perception {
namespace {

cv::Mat gray_texture(int w, int h, unsigned seed) {
  cv::Mat c = testing::texture(w, h, seed, 2.0), g, f;
  cv::cvtColor(c, g, cv::COLOR_BGR2GRAY);
  cv::normalize(g, g, 10, 245, cv::NORM_MINMAX);  // full contrast: gain and offset separable
  g.convertTo(f, CV_32F);
  return f;
}

// cur(p) = (1+gain)·prev(p + u(p)) + offset, the model's own convention.
cv::Mat apply(const cv::Mat& prev, const AffineIllum& m) {
  cv::Mat mx(prev.size(), CV_32FC1), my(prev.size(), CV_32FC1);
  const double cx = (prev.cols - 1) / 2.0, cy = (prev.rows - 1) / 2.0;
  for (int y = 0; y < prev.rows; ++y)
    for (int x = 0; x < prev.cols; ++x) {
      const auto f = m.flow(x, y, cx, cy);
      mx.at<float>(y, x) = static_cast<float>(x + f.x);
      my.at<float>(y, x) = static_cast<float>(y + f.y);
    }
  cv::Mat out;
  cv::remap(prev, out, mx, my, cv::INTER_LINEAR, cv::BORDER_REFLECT);  // as the estimator interpolates
  return out * (1.0 + m.gain) + m.offset;
}

TEST(Motion2d, RecoversAffineMotionAndIllumination) {
  const cv::Mat prev = gray_texture(320, 160, 1);
  AffineIllum truth;
  truth.a = {2.3, 0.004, -0.003, -1.1, 0.002, 0.005};
  truth.gain = 0.12;
  truth.offset = -6.0;
  const cv::Mat cur = apply(prev, truth);
  cv::Mat valid(prev.size(), CV_8UC1, cv::Scalar(255));
  valid(cv::Rect(0, 0, 320, 8)).setTo(0);  // keep off the reflected border
  valid(cv::Rect(0, 152, 320, 8)).setTo(0);
  valid(cv::Rect(0, 0, 8, 160)).setTo(0);
  valid(cv::Rect(312, 0, 8, 160)).setTo(0);
  Motion2dConfig cfg;
  cfg.finest_iterations = 4;
  const auto r = estimate_dominant_motion(prev, cur, valid, cfg);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.model.a[0], truth.a[0], 0.05);
  EXPECT_NEAR(r.model.a[3], truth.a[3], 0.05);
  EXPECT_NEAR(r.model.a[1], truth.a[1], 1e-3);
  EXPECT_NEAR(r.model.a[5], truth.a[5], 1e-3);
  EXPECT_NEAR(r.model.gain, truth.gain, 0.02);
  EXPECT_NEAR(r.model.offset, truth.offset, 2.0);
  cv::Mat res, res_valid;
  compensated_residual(prev, cur, valid, r.model, false, res, res_valid);
  EXPECT_LT(cv::mean(cv::abs(res), res_valid)[0], 1.0);
}

TEST(Motion2d, OutlierRegionDoesNotBiasTheFitAndStandsOutInTheResidual) {
  const cv::Mat prev = gray_texture(320, 160, 2);
  AffineIllum truth;
  truth.a = {1.5, 0, 0, 0.5, 0, 0};
  cv::Mat cur = apply(prev, truth);
  const cv::Rect patch(140, 60, 40, 40);
  gray_texture(40, 40, 99).copyTo(cur(patch));  // an independently moving object
  cv::Mat valid(prev.size(), CV_8UC1, cv::Scalar(0));
  valid(cv::Rect(8, 8, 304, 144)).setTo(255);
  const auto r = estimate_dominant_motion(prev, cur, valid, Motion2dConfig{});
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.model.a[0], 1.5, 0.1);
  EXPECT_NEAR(r.model.a[3], 0.5, 0.1);
  cv::Mat res, res_valid;
  compensated_residual(prev, cur, valid, r.model, false, res, res_valid);
  const double inside = cv::mean(cv::abs(res(patch)))[0];
  cv::Mat outside_mask = res_valid.clone();
  outside_mask(patch).setTo(0);
  const double outside = cv::mean(cv::abs(res), outside_mask)[0];
  EXPECT_GT(inside, 8.0 * outside);
}

TEST(Motion2d, WrapAroundShiftOfAPanorama) {
  const cv::Mat prev = gray_texture(360, 90, 3);
  // A head yaw is a horizontal shift with wrap: shift by 7.4 columns.
  cv::Mat mx(prev.size(), CV_32FC1), my(prev.size(), CV_32FC1);
  for (int y = 0; y < prev.rows; ++y)
    for (int x = 0; x < prev.cols; ++x) {
      mx.at<float>(y, x) = static_cast<float>(x + 7.4);
      my.at<float>(y, x) = static_cast<float>(y);
    }
  cv::Mat cur;
  cv::remap(prev, cur, mx, my, cv::INTER_CUBIC, cv::BORDER_WRAP);
  cv::Mat valid(prev.size(), CV_8UC1, cv::Scalar(255));
  Motion2dConfig cfg;
  cfg.wrap_x = true;
  const auto r = estimate_dominant_motion(prev, cur, valid, cfg);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.model.a[0], 7.4, 0.1);
  EXPECT_NEAR(r.model.a[3], 0.0, 0.1);
}

TEST(Motion2d, NoUsablePixelsIsReportedNotACrash) {
  const cv::Mat prev = gray_texture(64, 32, 4);
  const cv::Mat valid = cv::Mat::zeros(prev.size(), CV_8UC1);
  const auto r = estimate_dominant_motion(prev, prev, valid, Motion2dConfig{});
  EXPECT_FALSE(r.ok);
}

}  // namespace
}  // namespace panohead::perception
