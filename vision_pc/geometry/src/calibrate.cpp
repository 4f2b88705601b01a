#include "panohead/geometry/calibrate.hpp"

#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/ccalib/omnidir.hpp>
#include <opencv2/imgproc.hpp>

namespace panohead::geometry {

std::vector<cv::Point3d> board_points(const BoardSpec& board) {
  std::vector<cv::Point3d> p;
  for (int r = 0; r < board.inner_corners.height; ++r) {
    for (int c = 0; c < board.inner_corners.width; ++c) p.emplace_back(c * board.square_m, r * board.square_m, 0.0);
  }
  return p;
}

bool find_board(const cv::Mat& image, const BoardSpec& board, std::vector<cv::Point2d>& corners) {
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = image;
  }
  std::vector<cv::Point2f> found;
  if (!cv::findChessboardCorners(gray, board.inner_corners, found,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return false;
  }
  cv::cornerSubPix(gray, found, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  corners.assign(found.begin(), found.end());
  return true;
}

OmnidirResult calibrate_omnidir(const std::vector<std::vector<cv::Point3d>>& object_points,
                                const std::vector<std::vector<cv::Point2d>>& image_points, cv::Size image_size) {
  if (object_points.size() != image_points.size()) throw std::runtime_error("object/image point view counts differ");
  if (object_points.size() < 3) {
    throw std::runtime_error("need at least 3 views with a detected board, got " + std::to_string(object_points.size()));
  }
  std::vector<cv::Mat> obj, img;
  for (std::size_t i = 0; i < object_points.size(); ++i) {
    if (object_points[i].size() != image_points[i].size() || object_points[i].size() < 4) {
      throw std::runtime_error("view " + std::to_string(i) + ": corner count mismatch");
    }
    obj.push_back(cv::Mat(object_points[i], true).reshape(3, 1));
    img.push_back(cv::Mat(image_points[i], true).reshape(2, 1));
  }
  cv::Mat k, xi, d, idx;
  std::vector<cv::Mat> rvecs, tvecs;
  OmnidirResult r;
  try {
    r.rms_px = cv::omnidir::calibrate(obj, img, image_size, k, xi, d, rvecs, tvecs, cv::omnidir::CALIB_FIX_SKEW,
                                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 300, 1e-10), idx);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(std::string("cv::omnidir::calibrate failed: ") + e.what());
  }
  r.gamma1_px = k.at<double>(0, 0);
  r.skew = k.at<double>(0, 1);
  r.cx_px = k.at<double>(0, 2);
  r.gamma2_px = k.at<double>(1, 1);
  r.cy_px = k.at<double>(1, 2);
  r.xi = xi.at<double>(0);
  r.k1 = d.at<double>(0);
  r.k2 = d.at<double>(1);
  r.p1 = d.at<double>(2);
  r.p2 = d.at<double>(3);
  for (int i = 0; i < static_cast<int>(idx.total()); ++i) r.used_views.push_back(idx.at<int>(i));
  return r;
}

CameraCalibration to_camera_calibration(const OmnidirResult& r, const Mirror& mirror, cv::Size image_size) {
  CameraCalibration c;
  c.mirror = mirror;
  const double eta = mirror.eta();
  // γ and ξ are strongly correlated for ξ near 1, so the calibrated ξ rarely equals the mirror's.
  // Our model keeps the mirror's ξ; pick the focal that best matches omnidir's radial mapping
  // ρ(ε) ∝ cos ε/(ξ − sin ε) over the mirror's valid elevations (least squares, closed form).
  double num = 0.0, den = 0.0;
  const double el0 = mirror.elevation_at_r(mirror.r_min_m), el1 = mirror.elevation_at_r(mirror.r_max_m);
  for (int i = 0; i <= 100; ++i) {
    const double el = el0 + (el1 - el0) * i / 100.0;
    const double g_cal = std::cos(el) / (r.xi - std::sin(el)), g_mirror = eta * std::cos(el) / (mirror.xi() - std::sin(el));
    num += g_cal * g_mirror;
    den += g_mirror * g_mirror;
  }
  const double scale = num / den;  // fx = γ·scale (= γ/η when the two ξ agree)
  c.intrinsics.width_px = image_size.width;
  c.intrinsics.height_px = image_size.height;
  c.intrinsics.fx_px = r.gamma1_px * scale;
  c.intrinsics.fy_px = r.gamma2_px * scale;
  c.intrinsics.skew = r.skew * scale;
  c.intrinsics.cx_px = r.cx_px;
  c.intrinsics.cy_px = r.cy_px;
  c.distortion = {r.k1 / (eta * eta), r.k2 / (eta * eta * eta * eta), r.p1 / eta, r.p2 / eta};
  return c;
}

}  // namespace panohead::geometry
