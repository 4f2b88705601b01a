#pragma once
// Robust multiresolution estimation of the dominant 2D motion between two images, after
// Odobez & Bouthemy (Motion2D, 1995): an affine flow field plus a global illumination change,
// fitted by iteratively reweighted least squares (Tukey biweight) coarse to fine.
//
// Model (pixel coordinates p = (x, y) of the *current* image, centred on the image centre c):
//   cur(p) ≈ (1 + gain) · prev(p + u(p)) + offset,
//   u(p) = [a0 + a1·(x − cx) + a2·(y − cy),  a3 + a4·(x − cx) + a5·(y − cy)]   (pixels).
// The illumination term (gain, offset) is what keeps a global lighting change from being read as
// motion. Pixels that move differently from the dominant motion get Tukey weight 0 and show up in the
// compensated residual, which is what segmentation thresholds.
#include <array>
#include <opencv2/core.hpp>

namespace panohead::perception {

struct AffineIllum {
  std::array<double, 6> a{};  // a0..a5 above (px, px/px)
  double gain = 0.0;          // relative (cur = (1+gain)·prev + offset)
  double offset = 0.0;        // grey levels (same units as the images)
  // Flow at p, in pixels, with (cx, cy) the centre used in the fit.
  cv::Point2d flow(double x, double y, double cx, double cy) const {
    const double dx = x - cx, dy = y - cy;
    return {a[0] + a[1] * dx + a[2] * dy, a[3] + a[4] * dx + a[5] * dy};
  }
};

struct Motion2dConfig {
  int levels = 3;               // pyramid levels used (1 = full resolution only)
  int iterations = 4;           // IRLS / Gauss–Newton iterations per level
  int finest_iterations = 2;    // iterations at level 0 (the most expensive one)
  double tukey_c = 4.685;       // Tukey constant, in robust standard deviations
  double min_sigma = 1.0;       // floor of the robust residual scale (grey levels)
  bool wrap_x = false;          // horizontal wrap-around (360° panoramas)
};

struct Motion2dResult {
  AffineIllum model;
  double sigma = 0.0;        // robust residual scale at the finest level (grey levels)
  double inlier_ratio = 0.0; // fraction of valid pixels with non-zero weight
  bool ok = false;           // false when too few valid pixels or a singular system
};

// Estimates the dominant motion prev → cur. Both images CV_32FC1 of the same size; `valid` is CV_8UC1
// (non-zero = pixel usable in both images), same size. `initial` seeds the coarsest level.
Motion2dResult estimate_dominant_motion(const cv::Mat& prev, const cv::Mat& cur, const cv::Mat& valid,
                                        const Motion2dConfig& config, const AffineIllum& initial = {});

// Compensated residual r(p) = cur(p) − (1+gain)·prev(p + u(p)) − offset (CV_32FC1), and the mask of
// pixels where prev(p + u(p)) falls inside the image (or wraps, with wrap_x) and `valid` holds.
void compensated_residual(const cv::Mat& prev, const cv::Mat& cur, const cv::Mat& valid, const AffineIllum& model,
                          bool wrap_x, cv::Mat& residual, cv::Mat& residual_valid);

}  // namespace panohead::perception
