#include "panohead/perception/motion2d.hpp"

#include "../src/dot_products.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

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

// Motion2D on a 720×154 wrapped panorama: a yaw-like shift with a small affine part, gain and
// offset, noise, an outlier patch (a mover) and an unseen band: every branch of the IRLS runs.
inline Motion2dResult golden_fit() {
  cv::Mat c = testing::texture(720, 154, 11, 2.0), g, prev;
  cv::cvtColor(c, g, cv::COLOR_BGR2GRAY);
  cv::normalize(g, g, 10, 245, cv::NORM_MINMAX);
  g.convertTo(prev, CV_32F);
  cv::Mat mx(prev.size(), CV_32FC1), my(prev.size(), CV_32FC1);
  for (int y = 0; y < prev.rows; ++y)
    for (int x = 0; x < prev.cols; ++x) {
      mx.at<float>(y, x) = static_cast<float>(x + 3.3 + 0.002 * (x - 359.5));
      my.at<float>(y, x) = static_cast<float>(y - 0.6 + 0.003 * (y - 76.5));
    }
  cv::Mat cur, noise(prev.size(), CV_32FC1);
  cv::remap(prev, cur, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
  cur = cur * 1.07 - 4.0 + noise;
  cv::Mat patch = cur(cv::Rect(700, 40, 60 - 40, 50));  // a mover at the seam side
  rng.fill(patch, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::Mat valid(prev.size(), CV_8UC1, cv::Scalar(255));
  valid(cv::Rect(0, 140, 720, 14)).setTo(0);
  valid(cv::Rect(100, 0, 30, 154)).setTo(0);
  Motion2dConfig cfg;
  cfg.wrap_x = true;
  cfg.finest_iterations = 2;
  return estimate_dominant_motion(prev, cur, valid, cfg);
}

// The fit of ea99511 (plain-loop dots) on this input, to the last bit: the SSE dots must not
// change a single rounding.
TEST(Motion2d, FitIsBitIdenticalToTheScalarNormalEquations) {
#if !defined(__SSE2__)
  // The bits were recorded on x86-64 with SSE2. Built with __SSE2__ undefined there, the gain
  // differs in its last bits while the dots stay bit-identical (SseDotsAreBitIdenticalToThePlainLoop
  // passes): the rest of the fit (Eigen's scalar path) rounds differently.
  GTEST_SKIP() << "golden bits recorded on x86-64 with SSE2; without it the fit's other code rounds differently";
#endif
  const Motion2dResult r = golden_fit();
  ASSERT_TRUE(r.ok);
  const std::array<double, 6> a = {0x1.a65d08d45054cp+1, 0x1.06bbf4b5707b1p-9, 0x1.519de5cda426ap-15,
                                   -0x1.32f9ce59a9de6p-1, 0x1.718018991a469p-18, 0x1.8d383ab0332ap-9};
  for (int k = 0; k < 6; ++k) EXPECT_EQ(r.model.a[static_cast<std::size_t>(k)], a[static_cast<std::size_t>(k)]) << "a" << k;
  EXPECT_EQ(r.model.gain, 0x1.2193a32319a1fp-4);
  EXPECT_EQ(r.model.offset, -0x1.05991cbf7e0fp+2);
  EXPECT_EQ(r.sigma, 0x1.03f3aeb4d6a16p+1);
  EXPECT_EQ(r.inlier_ratio, 0x1.fb090c6960f89p-1);
}

TEST(Motion2d, SseDotsAreBitIdenticalToThePlainLoop) {
  cv::RNG rng(9);
  for (const std::size_t n : {0u, 1u, 7u, 8u, 9u, 31u, 360u, 361u, 727u}) {
    for (int trial = 0; trial < 4; ++trial) {
      std::vector<float> a(n), b0(n), b1(n), b2(n), b3(n);
      for (auto* v : {&a, &b0, &b1, &b2, &b3}) {
        for (float& x : *v) x = static_cast<float>(rng.uniform(-300.0, 300.0)) * (rng.uniform(0, 4) == 0 ? 1e-3f : 1.f);
      }
      if (trial == 3 && n > 2) {  // a NaN and an infinity propagate the same way
        b1[n / 2] = std::numeric_limits<float>::quiet_NaN();
        b2[n - 1] = std::numeric_limits<float>::infinity();
      }
      float got4[4], want4[4], got1[1], want1[1];
      dots<4>(a.data(), {b0.data(), b1.data(), b2.data(), b3.data()}, n, got4);
      dots_plain<4>(a.data(), {b0.data(), b1.data(), b2.data(), b3.data()}, n, want4);
      dots<1>(a.data(), {b3.data()}, n, got1);
      dots_plain<1>(a.data(), {b3.data()}, n, want1);
      EXPECT_EQ(std::memcmp(got4, want4, sizeof got4), 0) << "n " << n << " trial " << trial;
      EXPECT_EQ(std::memcmp(got1, want1, sizeof got1), 0) << "n " << n << " trial " << trial;
      if (trial == 3 && n > 2) {
        EXPECT_TRUE(std::isnan(got4[1]) && std::isinf(got4[2]));
      }
    }
  }
}

TEST(Motion2d, NoUsablePixelsIsReportedNotACrash) {
  const cv::Mat prev = gray_texture(64, 32, 4);
  const cv::Mat valid = cv::Mat::zeros(prev.size(), CV_8UC1);
  const auto r = estimate_dominant_motion(prev, prev, valid, Motion2dConfig{});
  EXPECT_FALSE(r.ok);
}

}  // namespace
}  // namespace panohead::perception
