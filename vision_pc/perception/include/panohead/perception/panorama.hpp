#pragma once
// Low-resolution cylindrical panoramas of an omni image, the working space of segmentation.
//
// Column j ↔ azimuth α_j = −π + (j + ½)·2π/W, row i ↔ elevation ε_i = ε_max − (i + ½)·(ε_max − ε_min)/H,
// both seen from the camera's own viewpoint in rig axes (all mirror axes are parallel to z, so a head
// yaw is a pure horizontal shift of the panorama). The map is precomputed once from the camera model
// (a ray → pixel function supplied by the geometry library). Unwarping a full-resolution frame at
// `level` L ≥ 1 averages, for each panorama pixel, the 2^L × 2^L block of full-resolution pixels
// centred (within ½ px) on its ray: the same anti-aliasing scale as L pyrDown steps, but only the
// ≈ W·H·4^L pixels the panorama needs are read (a 2560×1920 frame has 4.9 M, the 720×154 panorama at
// L = 2 reads 1.8 M) and no intermediate image is written. Other inputs (L = 0, or an image whose
// size differs from the calibration's) take L pyrDown steps and one cv::remap.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace panohead::perception {

struct PanoramaSpec {
  int width_px = 720;             // columns over 360° of azimuth
  int height_px = 180;            // rows over [elevation_min, elevation_max]
  double elevation_min_rad = -0.7;
  double elevation_max_rad = 0.7;
  int level = 2;                  // pyrDown steps applied to the omni image before unwarping

  double azimuth_step_rad() const;
  double elevation_step_rad() const;
  double col_to_azimuth(double col) const;
  double row_to_elevation(double row) const;
  double azimuth_to_col(double azimuth_rad) const;  // in [−½, W − ½)
  double elevation_to_row(double elevation_rad) const;
  Eigen::Vector3d direction(double col, double row) const;  // unit ray (rig axes)
};

// Unit direction (rig axes, from the camera viewpoint) → full-resolution pixel, or nothing when the
// direction is outside the mirror's valid ring.
using RayToPixel = std::function<std::optional<Eigen::Vector2d>(const Eigen::Vector3d&)>;

struct PanoramaMap {
  PanoramaSpec spec;
  cv::Mat map1, map2;  // fixed-point maps for cv::remap (from omni pixels at `level`)
  cv::Mat valid;       // CV_8UC1: 255 where the direction is seen by the mirror
  cv::Size full_size;  // the calibration's image size
  cv::Mat block_xy;    // CV_32SC2: top-left full-resolution pixel of each panorama pixel's block, (−1, −1) unseen
  // The seen panorama pixels (row-major index) ordered by their block's position in the frame, so
  // the unwarp reads the frame top to bottom once instead of jumping along the mirror's circles.
  std::vector<std::int32_t> block_order;
  // block_xy of those pixels in that order: read sequentially, not looked up at each pixel's place
  // in the panorama (a cache miss per block ahead of the prefetch, perf).
  std::vector<cv::Vec2i> block_xy_in_order;
};

PanoramaMap build_panorama_map(const PanoramaSpec& spec, const RayToPixel& ray_to_pixel, cv::Size full_size);

// Unwarps an omni frame (see above: block average for CV_8UC3 / CV_8UC1 frames of the calibration's
// size at level ≥ 1, else spec.level pyrDown steps and a remap; any type cv::remap accepts).
void unwarp(const cv::Mat& omni_full, const PanoramaMap& map, cv::Mat& panorama);

// Panorama → panorama map that samples the previous frame where the static world seen at (col, row)
// now was then: d_prev = R_rel · d_cur. CV_32FC1 maps in panorama pixels (columns wrap).
void ego_warp_maps(const PanoramaSpec& spec, const Eigen::Matrix3d& r_rel, cv::Mat& mapx, cv::Mat& mapy);

}  // namespace panohead::perception
