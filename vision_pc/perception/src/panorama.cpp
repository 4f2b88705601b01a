#include "panohead/perception/panorama.hpp"

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace panohead::perception {

double PanoramaSpec::azimuth_step_rad() const { return 2.0 * std::numbers::pi / width_px; }
double PanoramaSpec::elevation_step_rad() const { return (elevation_max_rad - elevation_min_rad) / height_px; }
double PanoramaSpec::col_to_azimuth(double col) const { return -std::numbers::pi + (col + 0.5) * azimuth_step_rad(); }
double PanoramaSpec::row_to_elevation(double row) const { return elevation_max_rad - (row + 0.5) * elevation_step_rad(); }
double PanoramaSpec::azimuth_to_col(double azimuth_rad) const {
  double c = (azimuth_rad + std::numbers::pi) / azimuth_step_rad() - 0.5;
  c = std::fmod(c + 0.5, static_cast<double>(width_px));
  if (c < 0) c += width_px;
  return c - 0.5;
}
double PanoramaSpec::elevation_to_row(double elevation_rad) const {
  return (elevation_max_rad - elevation_rad) / elevation_step_rad() - 0.5;
}
Eigen::Vector3d PanoramaSpec::direction(double col, double row) const {
  const double a = col_to_azimuth(col), e = row_to_elevation(row);
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

PanoramaMap build_panorama_map(const PanoramaSpec& spec, const RayToPixel& ray_to_pixel, cv::Size full_size) {
  PanoramaMap m;
  m.spec = spec;
  cv::Mat mapx(spec.height_px, spec.width_px, CV_32FC1), mapy(spec.height_px, spec.width_px, CV_32FC1);
  m.valid = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  // pyrDown keeps pixel centres at even source pixels: x_level = x_full / 2^level.
  const double s = std::ldexp(1.0, -spec.level);
  const double w_l = std::ceil(full_size.width * s), h_l = std::ceil(full_size.height * s);
  for (int i = 0; i < spec.height_px; ++i) {
    for (int j = 0; j < spec.width_px; ++j) {
      const auto px = ray_to_pixel(spec.direction(j, i));
      float u = -10.f, v = -10.f;
      if (px) {
        const double ul = (*px)[0] * s, vl = (*px)[1] * s;
        if (ul >= 0 && vl >= 0 && ul <= w_l - 1 && vl <= h_l - 1) {
          u = static_cast<float>(ul);
          v = static_cast<float>(vl);
          m.valid.at<std::uint8_t>(i, j) = 255;
        }
      }
      mapx.at<float>(i, j) = u;
      mapy.at<float>(i, j) = v;
    }
  }
  cv::convertMaps(mapx, mapy, m.map1, m.map2, CV_16SC2);
  return m;
}

void unwarp(const cv::Mat& omni_full, const PanoramaMap& map, cv::Mat& panorama) {
  cv::Mat reduced = omni_full, tmp;
  for (int l = 0; l < map.spec.level; ++l) {
    cv::pyrDown(reduced, tmp);
    reduced = tmp;
  }
  cv::remap(reduced, panorama, map.map1, map.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

void ego_warp_maps(const PanoramaSpec& spec, const Eigen::Matrix3d& r_rel, cv::Mat& mapx, cv::Mat& mapy) {
  mapx.create(spec.height_px, spec.width_px, CV_32FC1);
  mapy.create(spec.height_px, spec.width_px, CV_32FC1);
  // A rotation about z (a pure yaw, or nothing) is a horizontal shift of the panorama.
  if (std::fabs(r_rel(2, 2) - 1.0) < 1e-12) {
    const double shift = std::atan2(r_rel(1, 0), r_rel(0, 0)) / spec.azimuth_step_rad();
    for (int i = 0; i < spec.height_px; ++i) {
      auto* mx = mapx.ptr<float>(i);
      auto* my = mapy.ptr<float>(i);
      for (int j = 0; j < spec.width_px; ++j) {
        mx[j] = static_cast<float>(j + shift);
        my[j] = static_cast<float>(i);
      }
    }
    return;
  }
  std::vector<double> ca(static_cast<std::size_t>(spec.width_px)), sa(ca.size());
  for (int j = 0; j < spec.width_px; ++j) {
    const double a = spec.col_to_azimuth(j);
    ca[static_cast<std::size_t>(j)] = std::cos(a);
    sa[static_cast<std::size_t>(j)] = std::sin(a);
  }
  for (int i = 0; i < spec.height_px; ++i) {
    auto* mx = mapx.ptr<float>(i);
    auto* my = mapy.ptr<float>(i);
    const double e = spec.row_to_elevation(i), ce = std::cos(e), se = std::sin(e);
    // d = R · (ce·ca, ce·sa, se): the se column is constant along the row.
    const Eigen::Vector3d z_part = r_rel.col(2) * se;
    const Eigen::Vector3d cx = r_rel.col(0) * ce, cy = r_rel.col(1) * ce;
    for (int j = 0; j < spec.width_px; ++j) {
      const Eigen::Vector3d d = cx * ca[static_cast<std::size_t>(j)] + cy * sa[static_cast<std::size_t>(j)] + z_part;
      const double a = std::atan2(d.y(), d.x());
      const double el = std::atan2(d.z(), std::hypot(d.x(), d.y()));
      mx[j] = static_cast<float>(spec.azimuth_to_col(a));
      my[j] = static_cast<float>(spec.elevation_to_row(el));
    }
  }
}

}  // namespace panohead::perception
