#pragma once
// Synthetic panoramas for unit tests: a textured world sampled through a known head rotation, so
// segmentation can be tested without the camera model or the renderer.
#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "panohead/perception/panorama.hpp"

namespace panohead::perception::testing {

// Smooth random colour texture, `w`×`h`, blurred with sigma `blur_px`.
inline cv::Mat texture(int w, int h, unsigned seed, double blur_px = 1.5) {
  cv::Mat t(h, w, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(t, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(t, t, cv::Size(0, 0), blur_px, blur_px, cv::BORDER_REFLECT);
  cv::normalize(t, t, 20, 235, cv::NORM_MINMAX);
  return t;
}

struct Disk {
  double azimuth_rad, elevation_rad, radius_rad;
};

// Renders the panorama seen by a rig with orientation r_base_rig: the world background is `world`
// (an equirectangular texture over azimuth [−π, π) × elevation [emin, emax] of the *base* frame);
// disks (in base-frame angles) are filled with `object` texture that moves with them.
inline cv::Mat render(const PanoramaSpec& spec, const Eigen::Matrix3d& r_base_rig, const cv::Mat& world,
                      double world_emin, double world_emax, const std::vector<Disk>& disks, const cv::Mat& object,
                      double gain = 1.0, double offset = 0.0) {
  cv::Mat mx(spec.height_px, spec.width_px, CV_32FC1), my(spec.height_px, spec.width_px, CV_32FC1);
  cv::Mat which(spec.height_px, spec.width_px, CV_32SC1, cv::Scalar(-1));
  cv::Mat ox(spec.height_px, spec.width_px, CV_32FC1), oy(spec.height_px, spec.width_px, CV_32FC1);
  for (int i = 0; i < spec.height_px; ++i)
    for (int j = 0; j < spec.width_px; ++j) {
      const Eigen::Vector3d d = r_base_rig * spec.direction(j, i);
      const double a = std::atan2(d.y(), d.x()), e = std::atan2(d.z(), std::hypot(d.x(), d.y()));
      mx.at<float>(i, j) = static_cast<float>((a + std::numbers::pi) / (2 * std::numbers::pi) * world.cols - 0.5);
      my.at<float>(i, j) = static_cast<float>((world_emax - e) / (world_emax - world_emin) * world.rows - 0.5);
      for (std::size_t k = 0; k < disks.size(); ++k) {
        double da = std::remainder(a - disks[k].azimuth_rad, 2 * std::numbers::pi) * std::cos(e);
        const double de = e - disks[k].elevation_rad;
        if (da * da + de * de < disks[k].radius_rad * disks[k].radius_rad) {
          which.at<int>(i, j) = static_cast<int>(k);
          // Object texture attached to the disk: coordinates relative to its centre.
          ox.at<float>(i, j) = static_cast<float>(object.cols / 2 + da / disks[k].radius_rad * object.cols / 2.2);
          oy.at<float>(i, j) = static_cast<float>(object.rows / 2 + de / disks[k].radius_rad * object.rows / 2.2);
        }
      }
    }
  cv::Mat bg, obj;
  cv::remap(world, bg, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
  cv::remap(object, obj, ox, oy, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  obj.copyTo(bg, which >= 0);
  bg.convertTo(bg, CV_8UC3, gain, offset);
  return bg;
}

}  // namespace panohead::perception::testing
