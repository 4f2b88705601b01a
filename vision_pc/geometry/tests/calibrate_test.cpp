// Calibration path: checkerboard images rendered with our own projection (a self-consistency test,
// see docs/geometry.md for the real-image procedure) → corner detection → cv::omnidir → rig block.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "panohead/geometry/calibrate.hpp"

namespace pg = panohead::geometry;

namespace {

// A half-size camera under the default mirror (rim at ~449 px in a 1280x960 image).
pg::CameraCalibration truth() {
  pg::CameraCalibration c;
  c.intrinsics = {1280, 960, 1350.0, 1350.0, 641.3, 478.2, 0.0};
  c.distortion = {0.0, 0.0, 0.0, 0.0};
  return c;
}

struct Pose {
  Eigen::Matrix3d r;  // board → camera-viewpoint frame
  Eigen::Vector3d t;  // board origin (first inner corner), m
};

Pose board_pose(double az, double el, double dist, double tilt) {
  // Board faces the viewpoint, centred on the direction (az, el), rotated in its plane by `tilt`.
  const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d ex = up.cross(d).normalized();
  Eigen::Vector3d ey = d.cross(ex).normalized();
  const Eigen::Vector3d ex2 = std::cos(tilt) * ex + std::sin(tilt) * ey, ey2 = -std::sin(tilt) * ex + std::cos(tilt) * ey;
  Pose p;
  p.r.col(0) = ex2;
  p.r.col(1) = ey2;
  p.r.col(2) = ex2.cross(ey2);
  const double sq = 0.03;
  p.t = dist * d - (4.0 * sq) * ex2 - (2.5 * sq) * ey2;  // centre the 9x6 corner grid on d
  return p;
}

// Renders the board (10x7 squares of 3 cm around the 9x6 inner corners, white margin) seen by `cam`.
cv::Mat render(const pg::OmniCamera& cam, const Pose& pose) {
  const auto& k = cam.calibration().intrinsics;
  cv::Mat img(k.height_px, k.width_px, CV_8UC1);
  const double sq = 0.03;
  const Eigen::Vector3d n = pose.r.col(2);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      double acc = 0.0;
      for (int s = 0; s < 4; ++s) {
        const pg::BackProjection b = cam.back_project({u - 0.25 + 0.5 * (s & 1), v - 0.25 + 0.5 * (s >> 1)});
        double val = 0.0;  // outside the valid ring: black (like a real mirror's surround)
        if (b.valid()) {
          val = 120.0;  // background grey
          const double den = b.ray.dot(n);
          if (std::abs(den) > 1e-9) {
            const double lam = pose.t.dot(n) / den;
            if (lam > 0) {
              const Eigen::Vector3d q = pose.r.transpose() * (lam * b.ray - pose.t);
              const double bx = q.x() / sq + 1.0, by = q.y() / sq + 1.0;  // squares from the board corner
              if (bx >= -0.6 && bx < 10.6 && by >= -0.6 && by < 7.6) {
                val = 255.0;
                if (bx >= 0 && bx < 10 && by >= 0 && by < 7) val = ((static_cast<int>(bx) + static_cast<int>(by)) % 2) ? 255.0 : 0.0;
              }
            }
          }
        }
        acc += val;
      }
      img.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(acc / 4.0 + 0.5);
    }
  }
  return img;
}

}  // namespace

TEST(Calibrate, SyntheticCheckerboardImagesRecoverTheCamera) {
  const pg::OmniCamera cam(truth(), Eigen::Vector3d::Zero());
  pg::BoardSpec board;
  board.square_m = 0.03;
  std::vector<std::vector<cv::Point3d>> obj;
  std::vector<std::vector<cv::Point2d>> img;
  double worst_corner = 0.0;
  int rendered = 0;
  for (int i = 0; i < 12; ++i) {
    const double az = -3.0 + 0.52 * i, el = (i % 3 == 0) ? -0.45 : (i % 3 == 1 ? -0.15 : 0.1);
    const Pose pose = board_pose(az, el, 0.30 + 0.03 * (i % 4), 0.3 * std::sin(1.7 * i));
    const cv::Mat im = render(cam, pose);
    ++rendered;
    std::vector<cv::Point2d> corners;
    if (!pg::find_board(im, board, corners)) continue;
    // The detected corners match our projection of the true board corners (up to ordering).
    const auto pts = pg::board_points(board);
    double best = 1e9;
    const int cols = board.inner_corners.width, rows = board.inner_corners.height;
    for (int flip = 0; flip < 4; ++flip) {  // the grid symmetries findChessboardCorners may report
      double w = 0.0;
      for (std::size_t k = 0; k < pts.size(); ++k) {
        int c = static_cast<int>(k) % cols, rr = static_cast<int>(k) / cols;
        if (flip & 1) c = cols - 1 - c;
        if (flip & 2) rr = rows - 1 - rr;
        const cv::Point3d& p = pts[static_cast<std::size_t>(rr * cols + c)];
        const Eigen::Vector3d x = pose.r * Eigen::Vector3d(p.x, p.y, p.z) + pose.t;
        const pg::Projection q = cam.project(x);
        w = std::max(w, std::hypot(q.pixel.x() - corners[k].x, q.pixel.y() - corners[k].y));
      }
      best = std::min(best, w);
    }
    worst_corner = std::max(worst_corner, best);
    obj.push_back(pts);
    img.push_back(corners);
  }
  ASSERT_GE(img.size(), 6u) << "boards detected in only " << img.size() << " of " << rendered << " rendered images";
  EXPECT_LT(worst_corner, 0.5);  // detection agrees with our projection

  const pg::OmnidirResult r = pg::calibrate_omnidir(obj, img, cv::Size(1280, 960));
  EXPECT_GE(r.used_views.size(), 6u);
  EXPECT_NEAR(r.xi, truth().mirror.xi(), 0.05);  // ξ is poorly determined near 1 (γ–ξ correlation)
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_NEAR(r.cx_px, 641.3, 1.0);
  EXPECT_NEAR(r.cy_px, 478.2, 1.0);
  const pg::CameraCalibration c = pg::to_camera_calibration(r, truth().mirror, cv::Size(1280, 960));
  // The converted calibration reprojects directions like the truth over the observed band.
  const pg::OmniCamera est(c, Eigen::Vector3d::Zero());
  double worst = 0.0;
  for (double el = -0.5; el <= 0.15; el += 0.05) {
    for (double az = -M_PI; az < M_PI; az += 0.2) {
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const pg::Projection a = cam.project_direction(d), b = est.project_direction(d);
      ASSERT_TRUE(a.valid());
      worst = std::max(worst, (a.pixel - b.pixel).norm());
    }
  }
  EXPECT_LT(worst, 1.5) << "fx " << c.intrinsics.fx_px << " xi " << r.xi << " (mirror " << truth().mirror.xi() << ")";
  RecordProperty("calibrated_xi", std::to_string(r.xi));
}

TEST(Calibrate, TooFewViewsIsAClearError) {
  try {
    pg::calibrate_omnidir({}, {}, cv::Size(640, 480));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3 views"), std::string::npos) << e.what();
  }
}
