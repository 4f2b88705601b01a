#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "panohead/perception/segmentation.hpp"

namespace panohead::perception {
namespace {

// The carry's arithmetic per pixel as the scalar loops up to ea99511 had it: cv::remap's taps
// (BORDER_WRAP in both directions) and weights (multiples of 1/32), the sum in tap order, then
// gain·sample + offset, NaN where not inside.
float scalar_carry(const cv::Mat& src, const cv::Mat& xy, const cv::Mat& frac, const cv::Mat& inside, float gain, float offset,
                   int i, int j) {
  const int w = src.cols, h = src.rows;
  const cv::Vec2s p = xy.at<cv::Vec2s>(i, j);
  const int f = frac.at<std::uint16_t>(i, j);
  constexpr int kTab = cv::INTER_TAB_SIZE;
  const float fx = static_cast<float>(f & (kTab - 1)) / kTab, fy = static_cast<float>(f >> cv::INTER_BITS) / kTab;
  const auto wrap = [](int q, int n) { return ((q % n) + n) % n; };
  const int x0 = wrap(p[0], w), x1 = wrap(p[0] + 1, w), y0 = wrap(p[1], h), y1 = wrap(p[1] + 1, h);
  const float sample = src.at<float>(y0, x0) * ((1.f - fy) * (1.f - fx)) + src.at<float>(y0, x1) * ((1.f - fy) * fx) +
                       src.at<float>(y1, x0) * (fy * (1.f - fx)) + src.at<float>(y1, x1) * (fy * fx);
  return inside.at<std::uint8_t>(i, j) ? gain * sample + offset : std::numeric_limits<float>::quiet_NaN();
}

TEST(StackCarry, SseSampleAndSelectAreBitIdenticalToTheScalarArithmetic) {
  // Every bit, NaN payloads and zero signs included: NaN and ±0 in the sources, a gain of 1 and an
  // offset of 0 (where −0 + 0 = +0 matters), a smooth head-turn map across the seam (long runs, the
  // SSE loop) and a random one (runs of 1–3: the scalar tail), unseen pixels anywhere.
  const int w = 157, h = 23, frames = 3;
  cv::RNG rng(17);
  for (const bool smooth : {true, false})
    for (const auto& [gain, offset] : {std::pair{1.f, 0.f}, std::pair{1.043f, -3.7f}}) {
      cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1), inside(h, w, CV_8UC1);
      for (int i = 0; i < h; ++i)
        for (int j = 0; j < w; ++j) {
          mx.at<float>(i, j) = static_cast<float>(smooth ? j - 40.37 + 0.01 * i : j + rng.uniform(-2.0, 2.0));
          my.at<float>(i, j) = static_cast<float>(smooth ? i + 0.29 - 0.002 * j : i + rng.uniform(-2.0, 2.0));
          inside.at<std::uint8_t>(i, j) = rng.uniform(0, 6) > 0 ? 1 : 0;
        }
      std::array<cv::Mat, frames> gray, out;
      for (auto& g : gray) {
        g.create(h, w, CV_32FC1);
        rng.fill(g, cv::RNG::UNIFORM, -50.0, 255.0);
        for (int n = 0; n < 40; ++n) g.at<float>(rng.uniform(0, h), rng.uniform(0, w)) = std::numeric_limits<float>::quiet_NaN();
        for (int n = 0; n < 40; ++n) g.at<float>(rng.uniform(0, h), rng.uniform(0, w)) = n % 2 ? -0.f : 0.f;
      }
      gray[2].setTo(-0.f);  // a sum of −0 products: its sign survives only × 1 without + 0
      cv::Mat xy, frac;
      cv::convertMaps(mx, my, xy, frac, CV_16SC2, false);
      carry_stack_frames(gray, out, {}, {}, xy, frac, cv::Mat(), inside, gain, offset);
      for (int k = 0; k < frames; ++k)
        for (int i = 0; i < h; ++i)
          for (int j = 0; j < w; ++j) {
            const float want = scalar_carry(gray[k], xy, frac, inside, gain, offset, i, j), got = out[k].at<float>(i, j);
            ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << smooth << " " << k << ": " << i << "," << j << " " << got << " " << want;
          }
    }
}

TEST(StackCarry, WholeStackEqualsOneCarryAndANearestRemapPerFrameBitForBit) {
  // carry_stack_frames decodes the map once for all frames: each frame must come out exactly as
  // when carried alone (tested against cv::remap in segmentation_test) and each mask as cv::remap(INTER_NEAREST,
  // BORDER_WRAP), also where the map leaves the image (columns and rows wrap).
  const int w = 83, h = 29, frames = 3;
  cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1), inside(h, w, CV_8UC1);
  cv::RNG rng(11);
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      mx.at<float>(i, j) = static_cast<float>(j + rng.uniform(-3.0, 3.0) + (j < 4 ? -5.0 : 0.0) + (j > w - 4 ? 5.0 : 0.0));
      my.at<float>(i, j) = static_cast<float>(i + rng.uniform(-3.0, 3.0));
      inside.at<std::uint8_t>(i, j) = rng.uniform(0, 8) > 0;
    }
  std::array<cv::Mat, frames> gray, mask, gray_out, mask_out;
  for (int k = 0; k < frames; ++k) {
    gray[k].create(h, w, CV_32FC1);
    rng.fill(gray[k], cv::RNG::UNIFORM, 0.0, 255.0);
    for (int n = 0; n < 30; ++n) gray[k].at<float>(rng.uniform(0, h), rng.uniform(0, w)) = std::numeric_limits<float>::quiet_NaN();
    mask[k].create(h, w, CV_8UC1);
    rng.fill(mask[k], cv::RNG::UNIFORM, 0, 256);
  }
  // A reused destination: written in place. A shared one: replaced, the sharer keeps its data.
  gray_out[0].create(h, w, CV_32FC1);
  const auto* reused = gray_out[0].data;
  gray_out[1].create(h, w, CV_32FC1);
  gray_out[1].setTo(7.f);
  const cv::Mat sharer = gray_out[1];
  cv::Mat xy, frac, near_xy, none;
  cv::convertMaps(mx, my, xy, frac, CV_16SC2, false);
  cv::convertMaps(mx, my, near_xy, none, CV_16SC2, true);
  const float gain = 0.97f, offset = 2.3f;
  carry_stack_frames(gray, gray_out, mask, mask_out, xy, frac, near_xy, inside, gain, offset);
  EXPECT_EQ(gray_out[0].data, reused);
  EXPECT_NE(gray_out[1].data, sharer.data);
  EXPECT_EQ(cv::countNonZero(sharer != 7.f), 0);
  int compared = 0;
  for (int k = 0; k < frames; ++k) {
    cv::Mat one, want_mask;
    carry_stack_frames({&gray[k], 1}, {&one, 1}, {}, {}, xy, frac, cv::Mat(), inside, gain, offset);
    cv::remap(mask[k], want_mask, near_xy, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_WRAP);
    ASSERT_EQ(gray_out[k].size(), one.size());
    for (int i = 0; i < h; ++i)
      for (int j = 0; j < w; ++j) {
        const float got = gray_out[k].at<float>(i, j), want = one.at<float>(i, j);
        if (std::isnan(want)) {
          ASSERT_TRUE(std::isnan(got)) << k << ": " << i << "," << j;
        } else {
          ASSERT_EQ(got, want) << k << ": " << i << "," << j;
          ++compared;
        }
        ASSERT_EQ(mask_out[k].at<std::uint8_t>(i, j), want_mask.at<std::uint8_t>(i, j)) << k << ": " << i << "," << j;
      }
  }
  EXPECT_GT(compared, frames * w * h / 2);
}

TEST(StackCarry, SmoothMapOfAHeadTurnEqualsRemapBitForBit) {
  // A head turn's map (a shift plus a small affine flow, across the 360° seam) gives long runs of
  // contiguous taps, which the carry reads as arrays: the same numbers as cv::remap + gain, and the
  // masks as cv::remap(INTER_NEAREST).
  const int w = 200, h = 40;
  cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1), inside(h, w, CV_8UC1, cv::Scalar(1));
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      mx.at<float>(i, j) = static_cast<float>(j + 37.3 + 0.004 * (j - 100) - 0.002 * (i - 20));
      my.at<float>(i, j) = static_cast<float>(i + 0.6 + 0.003 * (j - 100) + 0.001 * (i - 20));
    }
  inside.row(h - 1).setTo(0);
  std::array<cv::Mat, 2> gray, mask, gray_out, mask_out;
  cv::RNG rng(13);
  for (int k = 0; k < 2; ++k) {
    gray[k].create(h, w, CV_32FC1);
    rng.fill(gray[k], cv::RNG::UNIFORM, 0.0, 255.0);
    mask[k].create(h, w, CV_8UC1);
    rng.fill(mask[k], cv::RNG::UNIFORM, 0, 256);
  }
  cv::Mat xy, frac, near_xy, none;
  cv::convertMaps(mx, my, xy, frac, CV_16SC2, false);
  cv::convertMaps(mx, my, near_xy, none, CV_16SC2, true);
  const float gain = 1.02f, offset = -0.8f;
  carry_stack_frames(gray, gray_out, mask, mask_out, xy, frac, near_xy, inside, gain, offset);
  for (int k = 0; k < 2; ++k) {
    cv::Mat ref, want_mask;
    cv::remap(gray[k], ref, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
    cv::remap(mask[k], want_mask, near_xy, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_WRAP);
    for (int i = 0; i < h; ++i)
      for (int j = 0; j < w; ++j) {
        if (!inside.at<std::uint8_t>(i, j)) {
          ASSERT_TRUE(std::isnan(gray_out[k].at<float>(i, j)));
          continue;
        }
        ASSERT_EQ(gray_out[k].at<float>(i, j), gain * ref.at<float>(i, j) + offset) << k << ": " << i << "," << j;
        ASSERT_EQ(mask_out[k].at<std::uint8_t>(i, j), want_mask.at<std::uint8_t>(i, j)) << k << ": " << i << "," << j;
      }
  }
}

TEST(StackCarry, SampledEverywhereEqualsRemapOfImageAndMaskWithFloatMapsBitForBit) {
  // Sampled at every pixel (as Motion2D's warps are), the carry is cv::remap(INTER_LINEAR) and
  // cv::remap(INTER_NEAREST) with float maps, BORDER_WRAP (rows wrap too), bit for bit — also
  // where the map leaves the image by more than one period (the decoder's slow path) and across
  // the 360° seam.
  const int w = 90, h = 24;
  cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1), everywhere(h, w, CV_8UC1, cv::Scalar(1));
  cv::RNG rng(17);
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      // Row 3 jumps by three periods, row 5 by minus two; the rest is a head turn's smooth map
      // with noise, across the seam.
      const double far_x = i == 3 ? 3.0 * w : (i == 5 ? -2.0 * w : 0.0), far_y = i == 7 ? 2.5 * h : 0.0;
      mx.at<float>(i, j) = static_cast<float>(j + 41.7 + far_x + rng.uniform(-1.5, 1.5));
      my.at<float>(i, j) = static_cast<float>(i - 1.3 + far_y + rng.uniform(-1.5, 1.5));
    }
  cv::Mat gray(h, w, CV_32FC1), seen(h, w, CV_8UC1);
  rng.fill(gray, cv::RNG::UNIFORM, 0.0, 255.0);
  rng.fill(seen, cv::RNG::UNIFORM, 0, 2);
  seen *= 255;
  cv::Mat xy, frac, near_xy, none, got_gray, got_seen, want_gray, want_seen;
  cv::convertMaps(mx, my, xy, frac, CV_16SC2, false);
  cv::convertMaps(mx, my, near_xy, none, CV_16SC2, true);
  carry_stack_frames({&gray, 1}, {&got_gray, 1}, {&seen, 1}, {&got_seen, 1}, xy, frac, near_xy, everywhere, 1.f, 0.f);
  cv::remap(gray, want_gray, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
  cv::remap(seen, want_seen, mx, my, cv::INTER_NEAREST, cv::BORDER_WRAP);
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      ASSERT_EQ(got_gray.at<float>(i, j), want_gray.at<float>(i, j)) << i << "," << j;
      ASSERT_EQ(got_seen.at<std::uint8_t>(i, j), want_seen.at<std::uint8_t>(i, j)) << i << "," << j;
    }
}

}  // namespace
}  // namespace panohead::perception
