#pragma once
// Checkerboard calibration of one omni camera through cv::omnidir (opencv-contrib, Mei's unified
// model), and the conversion of its (γ1, γ2, s, cx, cy, ξ, k1, k2, p1, p2) to our rig-file block.
// Procedure: docs/geometry.md §Calibration.
//
// Conversion (docs/geometry.md): our normalised coordinate is x = η·m with m omnidir's, so
// fx = γ1/η, fy = γ2/η, skew = s/η, k1 = k1ω/η², k2 = k2ω/η⁴, p1 = p1ω/η, p2 = p2ω/η, where η is the
// mirror's b²/(e² + a²). ξ is a property of the mirror (2ae/(e² + a²)); when the calibrated ξ
// differs (γ and ξ trade off for ξ near 1), the focal is the least-squares match of the two radial
// mappings over the mirror's valid elevations instead of γ/η.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "panohead/geometry/camera.hpp"

namespace panohead::geometry {

struct BoardSpec {
  cv::Size inner_corners{9, 6};  // corners per row, per column
  double square_m = 0.025;
};

// Board corners in the board frame (z = 0), row-major as findChessboardCorners orders them.
std::vector<cv::Point3d> board_points(const BoardSpec& board);
// Finds the inner corners with sub-pixel refinement; false when the board is not found.
bool find_board(const cv::Mat& image, const BoardSpec& board, std::vector<cv::Point2d>& corners);

struct OmnidirResult {
  double rms_px = 0.0;
  double gamma1_px = 0.0, gamma2_px = 0.0, skew = 0.0, cx_px = 0.0, cy_px = 0.0, xi = 0.0;
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;
  std::vector<int> used_views;  // indices of the views cv::omnidir kept
};

// Runs cv::omnidir::calibrate (skew fixed to 0). Throws std::runtime_error with the reason when
// there are too few views or OpenCV fails.
OmnidirResult calibrate_omnidir(const std::vector<std::vector<cv::Point3d>>& object_points,
                                const std::vector<std::vector<cv::Point2d>>& image_points, cv::Size image_size);

// Our camera block from an omnidir result and the (known, manufactured) mirror.
CameraCalibration to_camera_calibration(const OmnidirResult& r, const Mirror& mirror, cv::Size image_size);

}  // namespace panohead::geometry
