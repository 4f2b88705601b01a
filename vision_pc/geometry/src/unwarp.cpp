#include "panohead/geometry/unwarp.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace panohead::geometry {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Fills one map entry from a direction seen by `cam`.
void set_entry(const OmniCamera& cam, const Eigen::Vector3d& dir, int i, int j, cv::Mat& mx, cv::Mat& my, cv::Mat& mask) {
  const Projection p = cam.project_direction(dir);
  // Bilinear remap reads the 2×2 neighbourhood: keep one pixel away from the border.
  const bool ok = p.valid() && p.pixel.x() >= 0.0 && p.pixel.y() >= 0.0 &&
                  p.pixel.x() <= cam.calibration().intrinsics.width_px - 1.0 &&
                  p.pixel.y() <= cam.calibration().intrinsics.height_px - 1.0;
  mx.at<float>(i, j) = ok ? static_cast<float>(p.pixel.x()) : -1.0f;
  my.at<float>(i, j) = ok ? static_cast<float>(p.pixel.y()) : -1.0f;
  mask.at<std::uint8_t>(i, j) = ok ? 255 : 0;
}
}  // namespace

PanoramaSpec PanoramaSpec::for_mirror(const Mirror& m, int width_px, int height_px, PanoramaProjection p) {
  PanoramaSpec s;
  s.width_px = width_px;
  s.height_px = height_px;
  s.elevation_min_rad = m.elevation_at_r(m.r_min_m);
  s.elevation_max_rad = m.elevation_at_r(m.r_max_m);
  s.projection = p;
  return s;
}

void Remapper::finalise() {
  cv::convertMaps(map_x_, map_y_, fixed_xy_, fixed_frac_, CV_16SC2);
}

void Remapper::apply(const cv::Mat& src, cv::Mat& dst) const {
  cv::remap(src, dst, fixed_xy_, fixed_frac_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

PanoramaUnwarper::PanoramaUnwarper(const OmniCamera& camera, const PanoramaSpec& spec) : spec_(spec) {
  map_x_.create(spec.height_px, spec.width_px, CV_32FC1);
  map_y_.create(spec.height_px, spec.width_px, CV_32FC1);
  mask_.create(spec.height_px, spec.width_px, CV_8UC1);
  for (int i = 0; i < spec.height_px; ++i) {
    const double el = elevation_of_row(i);
    for (int j = 0; j < spec.width_px; ++j) {
      const double az = azimuth_of_col(j);
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      set_entry(camera, d, i, j, map_x_, map_y_, mask_);
    }
  }
  finalise();
}

double PanoramaUnwarper::azimuth_of_col(double col) const {
  return spec_.azimuth0_rad + 2.0 * kPi * (col + 0.5) / spec_.width_px;
}

double PanoramaUnwarper::col_of_azimuth(double az) const {
  double c = (az - spec_.azimuth0_rad) / (2.0 * kPi) * spec_.width_px - 0.5;
  c = std::fmod(c, static_cast<double>(spec_.width_px));
  return c < 0.0 ? c + spec_.width_px : c;
}

// Row 0 is the top edge sample (elevation_max), row height−1 the bottom (elevation_min).
double PanoramaUnwarper::elevation_of_row(double row) const {
  const double f = spec_.height_px > 1 ? row / (spec_.height_px - 1.0) : 0.0;
  if (spec_.projection == PanoramaProjection::kEquirectangular) {
    return spec_.elevation_max_rad + f * (spec_.elevation_min_rad - spec_.elevation_max_rad);
  }
  const double t0 = std::tan(spec_.elevation_max_rad), t1 = std::tan(spec_.elevation_min_rad);
  return std::atan(t0 + f * (t1 - t0));
}

double PanoramaUnwarper::row_of_elevation(double el) const {
  double f;
  if (spec_.projection == PanoramaProjection::kEquirectangular) {
    f = (el - spec_.elevation_max_rad) / (spec_.elevation_min_rad - spec_.elevation_max_rad);
  } else {
    const double t0 = std::tan(spec_.elevation_max_rad), t1 = std::tan(spec_.elevation_min_rad);
    f = (std::tan(el) - t0) / (t1 - t0);
  }
  return f * (spec_.height_px - 1.0);
}

LonLatRectifier::LonLatRectifier(const Rig& rig, const LonLatSpec& spec) : spec_(spec), f1_(rig.f1()), f3_(rig.f3()) {
  const Eigen::Vector3d e3 = (f3_ - f1_).normalized();
  const Eigen::Vector3d e2 = Eigen::Vector3d::UnitY();
  r_.col(0) = e2.cross(e3);
  r_.col(1) = e2;
  r_.col(2) = e3;
  r1_.build(rig.camera1(), *this);
  r3_.build(rig.camera3(), *this);
}

double LonLatRectifier::phi_of_col(double col) const { return -kPi + 2.0 * kPi * (col + 0.5) / spec_.width_px; }
double LonLatRectifier::theta_of_row(double row) const {
  return spec_.height_px > 1 ? kPi * row / (spec_.height_px - 1.0) : 0.0;
}

Eigen::Vector3d LonLatRectifier::direction(double phi, double theta) const {
  return r_ * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
}

bool LonLatRectifier::point(double phi, double theta1, double theta3, Eigen::Vector3d& x) const {
  const double s = std::sin(theta3 - theta1);
  if (!(theta3 - theta1 > 0.0) || !(s > 1e-12)) return false;
  const double range1 = (f3_ - f1_).norm() * std::sin(theta3) / s;
  x = f1_ + range1 * direction(phi, theta1);
  return true;
}

void LonLatRectifier::Maps::build(const OmniCamera& cam, const LonLatRectifier& owner) {
  const auto& spec = owner.spec_;
  map_x_.create(spec.height_px, spec.width_px, CV_32FC1);
  map_y_.create(spec.height_px, spec.width_px, CV_32FC1);
  mask_.create(spec.height_px, spec.width_px, CV_8UC1);
  for (int i = 0; i < spec.height_px; ++i) {
    const double theta = owner.theta_of_row(i);
    const bool band = theta < spec.epipole_band_rad || theta > kPi - spec.epipole_band_rad;
    for (int j = 0; j < spec.width_px; ++j) {
      if (band) {
        map_x_.at<float>(i, j) = -1.0f;
        map_y_.at<float>(i, j) = -1.0f;
        mask_.at<std::uint8_t>(i, j) = 0;
        continue;
      }
      set_entry(cam, owner.direction(owner.phi_of_col(j), theta), i, j, map_x_, map_y_, mask_);
    }
  }
  finalise();
}

}  // namespace panohead::geometry
